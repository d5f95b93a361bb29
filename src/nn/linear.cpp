#include "trajcat/nn/linear.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "nn/onednn_gemm.h"
#include "nn/small_gemm.h"

namespace trajcat::nn {

namespace {

/// The split few-row product applies: inference, at most kSmallGemmMaxRows rows, at least
/// kSplitLinearMinFlops, more than one thread (on one, a BLAS is as fast or faster).
bool split_product_applies(const at::Tensor& x, const at::Tensor& weight, bool differentiable) {
  if (differentiable || weight.dim() != 2 || x.numel() > kSmallGemmMaxRows * weight.size(1)) {
    return false;
  }
  const double flops = 2.0 * static_cast<double>(x.numel()) * static_cast<double>(weight.size(0));
  return flops >= kSplitLinearMinFlops && !at::in_parallel_region() && at::get_num_threads() >= 2;
}

}  // namespace

at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  if (!x.defined() || !weight.defined()) return at::linear(x, weight, bias);
  const bool differentiable =
      at::GradMode::is_enabled() &&
      (x.requires_grad() || weight.requires_grad() || (bias.defined() && bias.requires_grad()));
  if (split_product_applies(x, weight, differentiable)) {
    const at::Tensor rows = x.contiguous();
    if (small_linear_applies(rows, weight, bias)) {
      return small_linear(rows, weight, bias, at::get_num_threads());
    }
  }
  if (onednn_gemm_applies(x, weight, bias)) return onednn_linear(x, weight, bias);
  return at::linear(x, weight, bias);
}

}  // namespace trajcat::nn
