#include "trajcat/nn/sinusoidal.h"

#include <cmath>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/linear.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

namespace {

/// ω_k = 2π / p_k, float64 [num_frequencies].
at::Tensor angular_frequencies(int64_t num_frequencies, double min_period, double max_period) {
  TRAJCAT_CHECK(num_frequencies >= 1, "sinusoidal features: num_frequencies must be >= 1, got {}",
                num_frequencies);
  TRAJCAT_CHECK(min_period > 0 && min_period <= max_period && std::isfinite(max_period),
                "sinusoidal features: need 0 < min_period <= max_period, got {} and {}", min_period,
                max_period);
  const at::Tensor k = at::arange(num_frequencies, at::TensorOptions().dtype(at::kDouble));
  const double step = num_frequencies > 1 ? 1.0 / static_cast<double>(num_frequencies - 1) : 0.0;
  const at::Tensor log_period =
      std::log(max_period) + k * (step * (std::log(min_period) - std::log(max_period)));
  return 2.0 * M_PI * at::exp(-log_period);
}

at::Tensor features_at(const at::Tensor& values, const at::Tensor& omega) {
  const at::Tensor phase = values.unsqueeze(-1) * omega;
  return at::cat({phase.sin(), phase.cos()}, -1);
}

}  // namespace

at::Tensor sinusoidal_features(const at::Tensor& values, int64_t num_frequencies, double min_period,
                               double max_period) {
  const at::Tensor omega = angular_frequencies(num_frequencies, min_period, max_period);
  TRAJCAT_CHECK(values.defined() && values.is_floating_point(),
                "sinusoidal features: values must be a floating tensor, got {}", shape_of(values));
  return features_at(values, omega.to(values.options()));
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
  omega_ =
      angular_frequencies(options_.num_frequencies(), options_.min_period(), options_.max_period());
  omega_float_ = omega_.to(at::kFloat);
}

torch::Tensor SinusoidalEmbeddingImpl::forward(const torch::Tensor& values) {
  TRAJCAT_CHECK(values.defined() && values.is_floating_point(),
                "sinusoidal embedding: values must be a floating tensor, got {}", shape_of(values));
  // ω is kept in float32 on the CPU (not a parameter or buffer: checkpoints are unchanged);
  // other dtypes or devices convert from the float64 original per call.
  const bool as_kept = values.scalar_type() == omega_float_.scalar_type() &&
                       values.device() == omega_float_.device();
  const at::Tensor omega = as_kept ? omega_float_ : omega_.to(values.options());
  return nn::linear(out_, at::gelu(nn::linear(in_, features_at(values, omega))));
}

}  // namespace trajcat::nn
