#include "trajcat/nn/linear.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "nn/small_gemm.h"

namespace trajcat::nn {

at::Tensor linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  const bool differentiable =
      at::GradMode::is_enabled() &&
      (x.requires_grad() || weight.requires_grad() || (bias.defined() && bias.requires_grad()));
  if (differentiable || !x.defined() || !weight.defined() || weight.dim() != 2 ||
      x.numel() > kSmallGemmMaxRows * weight.size(1)) {
    return at::linear(x, weight, bias);
  }
  // One thread: OpenBLAS is as fast or faster (src/nn/small_gemm.h). Split: trajcat's kernel.
  const double flops = 2.0 * static_cast<double>(x.numel()) * static_cast<double>(weight.size(0));
  const int threads = at::in_parallel_region() ? 1 : at::get_num_threads();
  if (threads < 2 || flops < kSplitLinearMinFlops) return at::linear(x, weight, bias);
  const at::Tensor rows = x.contiguous();
  if (!small_linear_applies(rows, weight, bias)) return at::linear(x, weight, bias);
  return small_linear(rows, weight, bias, threads);
}

}  // namespace trajcat::nn
