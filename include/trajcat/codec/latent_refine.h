#pragma once
/// Latent refinement: the encoder's latents of a chunk improved by gradient descent on the
/// decoder's reconstruction error of that same chunk, the decoder's weights fixed.
///
/// The encoder is amortized: one forward pass guesses the latents that the decoder would turn
/// back into the chunk, and on motions unlike its training data (a held-out task, an unseen
/// rate) the guess is not the best the decoder can do. A few Adam steps on the latents close
/// part of that gap at encode time: the code is still K × D_z numbers decoded by the same
/// causal decoder, only found better. Decoding is unchanged (and as fast); encoding costs
/// `steps` decoder forward and backward passes more.
///
///   LatentRefineOptions r;  r.steps = 20;
///   at::Tensor z = model->encode(x, fs, mask);                  // [B, K, D_z]
///   z = refine_latents(model, z, x, fs, mask, {}, r);          // never worse per window
///
/// Per window the latents with the lowest reconstruction error seen (the encoder's included)
/// are returned, so refinement never makes a window's error larger than the encoder's. With
/// latent_norm = rms every candidate is put back to unit RMS per token, as the encoder's are.
/// Runs with gradients enabled whatever the caller's grad mode (InferenceMode included), leaves
/// the model's weights and their .grad untouched, and returns latents without a graph.

#include <cstdint>

#include <torch/types.h>

#include "trajcat/codec/cat_model.h"

namespace trajcat::codec {

struct LatentRefineOptions {
  int64_t steps = 0;  ///< Adam steps on the latents (0 = the encoder's latents unchanged)
  double lr = 0.05;   ///< Adam step size, in latent units
  /// Throws trajcat::Error naming the option on steps < 0, or lr not finite or ≤ 0.
  void validate() const;
};

/// latents [B, K, D_z] (the encoder's), targets [B, N, D] in the model's units (normalized, as
/// encode() took them), fs [B] Hz, mask [B, N] (nonzero = real step; undefined = all real),
/// timestamps [B, N] seconds from each chunk's start (undefined = t / fs) → refined latents [B, K,
/// D_z] on the latents' device. Throws trajcat::Error on mismatched shapes or bad options.
torch::Tensor refine_latents(CatModel& model, const torch::Tensor& latents,
                             const torch::Tensor& targets, const torch::Tensor& fs,
                             const torch::Tensor& mask, const torch::Tensor& timestamps,
                             const LatentRefineOptions& options);

}  // namespace trajcat::codec
