#pragma once
/// Sinusoidal features of a real-valued scalar and a small MLP on top of them. CAT uses them
/// for frequency conditioning (features of log(fs)) and for the decoder's continuous-time action
/// queries (features of t / fs seconds).

#include <cstdint>

#include <ATen/core/Tensor.h>
#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

namespace trajcat::nn {

/// values [...] → [..., 2·num_frequencies] = [sin(ω_k v) for k] ++ [cos(ω_k v) for k], with
/// ω_k = 2π / p_k and periods p_k log-spaced from max_period (k = 0) to min_period (last).
/// Requires num_frequencies ≥ 1 and 0 < min_period ≤ max_period; trajcat::Error otherwise.
at::Tensor sinusoidal_features(const at::Tensor& values, int64_t num_frequencies, double min_period,
                               double max_period);

struct SinusoidalEmbeddingOptions {
  SinusoidalEmbeddingOptions(int64_t num_frequencies, int64_t out_dim)
      : num_frequencies_(num_frequencies), out_dim_(out_dim) {}
  TORCH_ARG(int64_t, num_frequencies);
  TORCH_ARG(int64_t, out_dim);
  TORCH_ARG(double, min_period) = 1.0;
  TORCH_ARG(double, max_period) = 10000.0;
};

/// sinusoidal_features → Linear(2·num_frequencies, out_dim) → GELU → Linear(out_dim, out_dim).
class SinusoidalEmbeddingImpl : public torch::nn::Module {
 public:
  explicit SinusoidalEmbeddingImpl(const SinusoidalEmbeddingOptions& options);

  /// values [...] (floating) → [..., out_dim].
  torch::Tensor forward(const torch::Tensor& values);

  const SinusoidalEmbeddingOptions& options() const { return options_; }

 private:
  SinusoidalEmbeddingOptions options_;
  torch::nn::Linear in_{nullptr};
  torch::nn::Linear out_{nullptr};
  at::Tensor omega_;        // ω_k, float64 [num_frequencies], from the options
  at::Tensor omega_float_;  // the same in float32
};
TORCH_MODULE(SinusoidalEmbedding);

}  // namespace trajcat::nn
