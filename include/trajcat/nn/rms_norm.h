#pragma once
/// RMSNorm (Zhang & Sennrich 2019): y = x / sqrt(mean(x², last dim) + eps) · weight, with a
/// learnable per-channel weight initialised to 1 and no bias.

#include <cstdint>

#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

namespace trajcat::nn {

struct RMSNormOptions {
  /* implicit */ RMSNormOptions(int64_t dim) : dim_(dim) {}
  TORCH_ARG(int64_t, dim);  ///< size of the normalized (last) dimension, ≥ 1
  TORCH_ARG(double, eps) = 1e-6;
};

class RMSNormImpl : public torch::nn::Module {
 public:
  explicit RMSNormImpl(const RMSNormOptions& options);

  /// x [..., dim] → [..., dim]. Throws trajcat::Error when the last dimension is not dim.
  torch::Tensor forward(const torch::Tensor& x);

  const RMSNormOptions& options() const { return options_; }
  const torch::Tensor& weight() const { return weight_; }  ///< [dim]

 private:
  RMSNormOptions options_;
  torch::Tensor weight_;
};
TORCH_MODULE(RMSNorm);

}  // namespace trajcat::nn
