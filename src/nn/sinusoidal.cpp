#include "trajcat/nn/sinusoidal.h"

#include <cmath>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

at::Tensor sinusoidal_features(const at::Tensor& values, int64_t num_frequencies, double min_period,
                               double max_period) {
  TRAJCAT_CHECK(num_frequencies >= 1, "sinusoidal features: num_frequencies must be >= 1, got {}",
                num_frequencies);
  TRAJCAT_CHECK(min_period > 0 && min_period <= max_period && std::isfinite(max_period),
                "sinusoidal features: need 0 < min_period <= max_period, got {} and {}", min_period,
                max_period);
  TRAJCAT_CHECK(values.defined() && values.is_floating_point(),
                "sinusoidal features: values must be a floating tensor, got {}", shape_of(values));
  const at::Tensor k = at::arange(num_frequencies, values.options().dtype(at::kDouble));
  const double step = num_frequencies > 1 ? 1.0 / static_cast<double>(num_frequencies - 1) : 0.0;
  const at::Tensor log_period =
      std::log(max_period) + k * (step * (std::log(min_period) - std::log(max_period)));
  const at::Tensor omega = (2.0 * M_PI * at::exp(-log_period)).to(values.scalar_type());
  const at::Tensor phase = values.unsqueeze(-1) * omega;
  return at::cat({phase.sin(), phase.cos()}, -1);
}

SinusoidalEmbeddingImpl::SinusoidalEmbeddingImpl(const SinusoidalEmbeddingOptions& options)
    : options_(options) {
  TRAJCAT_CHECK(options_.out_dim() >= 1, "sinusoidal embedding: out_dim must be >= 1, got {}",
                options_.out_dim());
  TRAJCAT_CHECK(options_.num_frequencies() >= 1,
                "sinusoidal embedding: num_frequencies must be >= 1, got {}",
                options_.num_frequencies());
  in_ = register_module("hidden",
                        torch::nn::Linear(2 * options_.num_frequencies(), options_.out_dim()));
  out_ = register_module("output", torch::nn::Linear(options_.out_dim(), options_.out_dim()));
}

torch::Tensor SinusoidalEmbeddingImpl::forward(const torch::Tensor& values) {
  at::Tensor features = sinusoidal_features(values, options_.num_frequencies(),
                                            options_.min_period(), options_.max_period());
  return out_(at::gelu(in_(features)));
}

}  // namespace trajcat::nn
