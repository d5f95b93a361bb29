#pragma once
/// RMSNorm as one kernel each way (private to trajcat_nn): libtorch 1.13 runs the expression
/// x · rsqrt(mean(x²) + eps) · w as five elementwise and reduction ops forward and about ten
/// backward, each a pass over the activations and a node of the autograd graph. Same values
/// as the expression up to float rounding; float32 CPU tensors only (others are made contiguous).
#include <ATen/core/Tensor.h>

namespace trajcat::nn {

/// Whether fused_rms_norm takes x (CPU float32, weight CPU float32) and it is not switched off
/// by TRAJCAT_UNFUSED_RMS_NORM=1.
bool fused_rms_norm_applies(const at::Tensor& x, const at::Tensor& weight);

/// x [..., D], weight [D] → x / sqrt(mean(x², last dim) + eps) · weight, differentiable in
/// both (autograd function) when grad mode is on and either requires grad.
at::Tensor fused_rms_norm(const at::Tensor& x, const at::Tensor& weight, double eps);

}  // namespace trajcat::nn
