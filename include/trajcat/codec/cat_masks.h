#pragma once
/// Attention masks of the CAT encoder and decoder. Token order is always the K register/latent
/// tokens first, then the N action tokens / queries. Masks are bool [B, K+N, K+N] with
/// mask[b, i, j] = true when token i may attend to token j.

#include <cstdint>

#include <ATen/core/Tensor.h>

#include "trajcat/codec/cat_config.h"

namespace trajcat::codec {

/// Encoder (full attention with key padding): every token may attend to every register and to
/// every valid action step. valid: bool [B, N] (true = real step, false = padding).
at::Tensor encoder_attention_mask(int64_t num_latents, const at::Tensor& valid);

/// Decoder. causal: latent tokens attend to latent tokens only; the query at time s_i attends
/// to all latent tokens and to the queries with s_j ≤ s_i (for ascending timestamps: to the
/// queries ≤ i). full: everything attends to everything. timestamps: [B, N] seconds.
at::Tensor decoder_attention_mask(int64_t num_latents, const at::Tensor& timestamps,
                                  DecoderMask mode);

/// decoder_attention_mask for n strictly ascending timestamps (the step times t / fs), which
/// is the same for every chunk: bool [1, K+n, K+n] with `options`' device.
at::Tensor decoder_step_mask(int64_t num_latents, int64_t n, DecoderMask mode,
                             const at::TensorOptions& options);

}  // namespace trajcat::codec
