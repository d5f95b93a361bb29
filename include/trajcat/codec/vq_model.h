#pragma once
/// The VQ codec's network (VQ-VLA style): a continuous-time transformer autoencoder with a
/// residual-VQ bottleneck. The autoencoder is CAT's (codec/cat_model.h) with the continuous
/// latents replaced by quantized ones, so VQ and CAT differ in the bottleneck and, by default,
/// in size: VqModelOptions' defaults (d_model 64, 2 blocks each side) are smaller than CAT's
/// small preset (128, 4); docs/results.md ("What sets the VQ codec's error floor") measured that
/// a wider VQ network does not lower its error at equal steps, a longer fit does:
///
///   encoder: [L registers ; W_in a_t] + embedding of log fs, F-RoPE at t / fs on the action
///            tokens, full attention (padded steps ignored) → registers → RMSNorm → Linear(d, dim)
///            → L latent vectors z_l ∈ R^dim (no normalization);
///   RVQ:     each z_l quantized by Q codebooks of C codewords (codec/residual_vq.h);
///   decoder: [Linear(dim, d) ẑ_l + slot_l ; e + MLP(sinusoidal(t / fs))] + embedding of log fs,
///            F-RoPE on the queries, asymmetric causal mask (query t sees every latent token and
///            the queries ≤ t) → RMSNorm → Linear(d, D).
///
/// The code of a chunk is therefore fixed-size (Q × L indices) at any rate and chunk length, and
/// decodes at any rate and length. Shapes: actions [B, N, D], fs [B] (Hz), mask [B, N] (true =
/// real step; undefined = all real), codes [B, Q, L] int64. Errors: trajcat::Error on shapes
/// (from CatModel and ResidualVQ).

#include <cstdint>

#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "trajcat/codec/cat_model.h"
#include "trajcat/codec/residual_vq.h"

namespace trajcat::codec {

struct VqModelOptions {
  explicit VqModelOptions(int64_t action_dim) : action_dim_(action_dim) {}
  /// The autoencoder's CatConfig (latent_norm none, no dispersive term, causal decoder).
  CatConfig autoencoder_config() const;
  TORCH_ARG(int64_t, action_dim);           ///< D
  TORCH_ARG(int64_t, tokens) = 4;           ///< L latent vectors per chunk
  TORCH_ARG(int64_t, dim) = 8;              ///< size of each latent vector
  TORCH_ARG(int64_t, quantizers) = 4;       ///< Q residual levels
  TORCH_ARG(int64_t, codebook_size) = 256;  ///< C codewords per level
  TORCH_ARG(int64_t, d_model) = 64;         ///< transformer width
  TORCH_ARG(int64_t, heads) = 4;            ///< attention heads (d_model / heads even)
  TORCH_ARG(int64_t, layers) = 2;           ///< blocks in the encoder and in the decoder each
  TORCH_ARG(int64_t, ffn_mult) = 4;         ///< FFN hidden width = ffn_mult · d_model
  TORCH_ARG(double, decay) = 0.99;          ///< EMA decay of the codebooks
};

/// Result of VqModel::forward.
struct VqOutput {
  torch::Tensor reconstruction;  ///< [B, N, D] decoded from the quantized latents
  torch::Tensor latents;         ///< [B, L, dim] encoder output before quantization
  torch::Tensor codes;           ///< [B, Q, L] int64
  torch::Tensor commitment;      ///< scalar, see ResidualVQ
};

class VqModelImpl : public torch::nn::Module {
 public:
  /// Throws trajcat::Error on invalid options (named).
  explicit VqModelImpl(const VqModelOptions& options);

  /// Training / evaluation pass: encode, quantize (updating the codebooks in train mode), decode
  /// at the input's step times with the straight-through gradient.
  VqOutput forward(const torch::Tensor& actions, const torch::Tensor& fs,
                   const torch::Tensor& mask = {});

  /// Initializes the codebooks from the encoder outputs of these chunks (no gradients).
  void initialize(const torch::Tensor& actions, const torch::Tensor& fs,
                  const torch::Tensor& mask = {});

  /// actions → codes [B, Q, L] (no gradients, no codebook updates).
  torch::Tensor encode(const torch::Tensor& actions, const torch::Tensor& fs,
                       const torch::Tensor& mask = {});
  /// codes [B, Q, L] (int64, −1 = level absent) → actions [B, n, D] at t / fs, t < n.
  torch::Tensor decode(const torch::Tensor& codes, const torch::Tensor& fs, int64_t n);

  const VqModelOptions& options() const { return options_; }
  ResidualVQ& rvq() { return rvq_; }

 private:
  VqModelOptions options_;
  CatModel autoencoder_{nullptr};
  ResidualVQ rvq_{nullptr};
};
TORCH_MODULE(VqModel);

}  // namespace trajcat::codec
