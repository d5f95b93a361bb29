#pragma once
/// y = x · wᵀ + bias for few rows of x, on the CPU in float32, for inference (no autograd).
///
/// OpenBLAS packs both operands into its blocked layout on every call. With few rows (a
/// batch-1 decode multiplies 20 rows by the paper preset's 512 × 2048 FFN weight) packing the
/// weight costs about as much as the product, and it runs on one thread whatever the thread
/// count. This kernel reads the weight as the module stores it ([out, in], row-major) exactly
/// once: each block of 3 weight rows stays in L1 while it is multiplied with every row of x
/// (dot products over `in`, 8 lanes at a time, 3 × 3 accumulators), and the output features
/// are split across threads. On one thread it is no faster than OpenBLAS (74–84 GFLOP/s
/// against 71–72 at in ≥ 512, slower at in = 128), so nn::linear uses it only to split a
/// product over threads. AVX-512 (16 lanes, 4 × 4 accumulators), AVX2 + FMA (8 lanes, 3 × 3)
/// and baseline versions, chosen at the first call from the CPU's features like the fused
/// attention (TRAJCAT_NO_AVX512=1 keeps the AVX2 one). Measured in docs/performance.md.

#include <ATen/core/Tensor.h>

namespace trajcat::nn {

/// Most rows of x small_linear takes.
inline constexpr int64_t kSmallGemmMaxRows = 64;

/// Whether small_linear takes these operands: x [rows ≤ kSmallGemmMaxRows, in] (any leading
/// dims, contiguous), weight [out, in] contiguous, bias undefined or [out] contiguous, all
/// float32 on the CPU, and TRAJCAT_UNFUSED_LINEAR is not "1".
bool small_linear_applies(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

/// x [..., in] · weightᵀ + bias → [..., out], the output features split over at most
/// `threads` threads. Not differentiable. Throws trajcat::Error on operands it does not take.
at::Tensor small_linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                        int threads);

}  // namespace trajcat::nn
