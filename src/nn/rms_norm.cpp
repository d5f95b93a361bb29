#include "trajcat/nn/rms_norm.h"

#include <ATen/ATen.h>

#include "nn/fused_rms_norm.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

RMSNormImpl::RMSNormImpl(const RMSNormOptions& options) : options_(options) {
  TRAJCAT_CHECK(options_.dim() >= 1, "RMSNorm: dim must be >= 1, got {}", options_.dim());
  weight_ = register_parameter("weight", torch::ones({options_.dim()}));
}

torch::Tensor RMSNormImpl::forward(const torch::Tensor& x) {
  TRAJCAT_CHECK(x.dim() >= 1 && x.size(-1) == options_.dim(),
                "RMSNorm: input must end in dimension {}, got shape {}", options_.dim(),
                shape_of(x));
  if (fused_rms_norm_applies(x, weight_)) return fused_rms_norm(x, weight_, options_.eps());
  // In place on the [..., 1] statistics: the same values with two temporaries fewer.
  at::Tensor inv_rms = x.pow(2).mean(-1, /*keepdim=*/true).add_(options_.eps()).rsqrt_();
  return x * inv_rms * weight_;
}

}  // namespace trajcat::nn
