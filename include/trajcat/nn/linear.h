#pragma once
/// A torch::nn::Linear applied by trajcat's choice of product: x [..., in] → [..., out].
///
/// - Float32 on the CPU (training and inference): oneDNN's GEMM (src/nn/onednn_gemm.h), with
///   its own backward, where the build found oneDNN. libtorch 1.13's CPU products run on
///   OpenBLAS, whose Debian 12 build uses its AVX2 kernels on AVX-512 CPUs it does not know
///   (Zen 4/5); oneDNN picks its kernels from the CPU's features. TRAJCAT_BLAS_LINEAR=1 turns
///   it off.
/// - Inference on few rows (no input requires grad, or grad mode off; at most 64 rows of x; at
///   least kSplitLinearMinFlops; more than one thread): a BLAS runs a product with so few rows
///   on one thread whatever the thread count, so trajcat's own product (src/nn/small_gemm.h)
///   splits the output features over the threads instead. TRAJCAT_UNFUSED_LINEAR=1 turns it
///   off.
/// - Anything else (other dtypes and devices): at::linear, as Python's nn.Linear (libtorch's
///   C++ module, torch::nn::functional::linear, runs a 3-D input as matmul plus a separate
///   bias pass; at::linear folds it into one addmm).
///
/// Same parameters, same result up to float rounding (other summation orders). Measured in
/// docs/performance.md.

#include <cstdint>

#include <ATen/core/Tensor.h>
#include <torch/nn/modules/linear.h>

namespace trajcat::nn {

/// Fewest floating-point operations (2 · rows · in · out) a split product must have: below it
/// waking another thread costs more than it saves.
inline constexpr double kSplitLinearMinFlops = 8e6;

/// x [..., in] · weightᵀ + bias → [..., out]; bias may be undefined.
at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

inline at::Tensor linear(const torch::nn::Linear& layer, const at::Tensor& x) {
  return linear(x, layer->weight, layer->bias);
}

}  // namespace trajcat::nn
