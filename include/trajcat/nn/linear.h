#pragma once
/// A torch::nn::Linear applied through at::linear: x [..., in] → [..., out].
///
/// libtorch 1.13's C++ module (torch::nn::functional::linear) runs a 3-D input as matmul and
/// then adds the bias in a second pass; at::linear, which Python's nn.Linear calls, folds a
/// contiguous 3-D input into one addmm. Same parameters, same result up to rounding.
///
/// Inference on few rows (no input requires grad, or grad mode off; CPU float32; at most 64 rows
/// of x; at least kSplitLinearMinFlops; more than one thread): OpenBLAS runs a product with so
/// few rows on one thread whatever the thread count, so trajcat's own product
/// (src/nn/small_gemm.h) splits the output features over the threads instead. Same result up
/// to float rounding (another summation order). TRAJCAT_UNFUSED_LINEAR=1 turns it off (A/B switch,
/// escape hatch). Measured in docs/performance.md.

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
