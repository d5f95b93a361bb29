#pragma once
/// The CAT tokenizer (DESIGN.md §3, paper §3.2): a transformer encoder that compresses a chunk of
/// N actions at control rate fs into K continuous latent tokens, and an asymmetric causal
/// transformer decoder that reconstructs the trajectory at any timestamps.
///
/// Encoder tokens: [K learnable registers ; W_in a_t for t < N] (+ embedding of log fs when
/// freq_conditioning). Pre-norm blocks with full attention; padded steps (mask false) are
/// ignored as keys. F-RoPE at t / fs (or at the steps' given times, encode_at) on action tokens
/// only (pos_encoding = frope), or learned
/// absolute embeddings of t added to action tokens (learned). Output registers → RMSNorm →
/// Linear(d, D_z) → unit RMS per token (latent_norm = rms).
///
/// Decoder tokens: [Linear(D_z, d) z_i + slot_i for i < K ; e_t for each timestamp s_t]
/// (+ embedding of log fs), with e_t = e + MLP(sinusoidal(s_t)) when query_time_embedding and
/// e_t = e otherwise (the learned slot_i tell the latent tokens apart). F-RoPE at s_t on the
/// queries only (frope), or learned embeddings of round(s_t · fs) (learned). Mask per
/// decoder_mask (codec/cat_masks.h). Output: RMSNorm → Linear(d, D) on the queries.
///
/// Every entry point converts its inputs to the model's dtype and device and throws
/// trajcat::Error naming the argument, the expected and the actual shape or value.

#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "trajcat/codec/cat_config.h"
#include "trajcat/nn/rms_norm.h"
#include "trajcat/nn/sinusoidal.h"
#include "trajcat/nn/transformer.h"

namespace trajcat::codec {

/// Result of CatModel::forward.
struct CatOutput {
  torch::Tensor reconstruction;  ///< [B, N, D] decoded at the input's step times t / fs
  torch::Tensor latents;         ///< [B, K, D_z]
};

class CatModelImpl : public torch::nn::Module {
 public:
  /// Validates the config (CatConfig::validate, action_dim required) and builds the modules.
  explicit CatModelImpl(const CatConfig& config);

  /// actions [B, N, D], fs [B] (Hz, > 0), mask [B, N] (true / nonzero = real step; undefined =
  /// all real) → latents [B, K, D_z]. With pos_encoding = learned, N ≤ max_length.
  /// timestamps [B, N] (seconds, floating, finite) are the steps' actual times: F-RoPE puts step
  /// i at (t_i − t_0) · time_scale (learned positions at round((t_i − t_0) · fs)); undefined =
  /// t_i = i / fs. fs always feeds the frequency conditioning (the nominal rate of a jittered
  /// window). With times i / fs the latents equal those without times up to float rounding.
  torch::Tensor encode(const torch::Tensor& actions, const torch::Tensor& fs,
                       const torch::Tensor& mask = {}, const torch::Tensor& timestamps = {});

  /// encode() at explicit times: actions [B, N, D], timestamps [B, N] seconds (required), fs [B]
  /// the nominal rate, mask [B, N] → latents [B, K, D_z].
  torch::Tensor encode_at(const torch::Tensor& actions, const torch::Tensor& timestamps,
                          const torch::Tensor& fs, const torch::Tensor& mask = {});

  /// latents [B, K, D_z], fs [B] → actions [B, n, D] at the step times t / fs, t < n.
  torch::Tensor decode(const torch::Tensor& latents, const torch::Tensor& fs, int64_t n);

  /// latents [B, K, D_z], timestamps [B, N] (seconds from the chunk start, any real values,
  /// ascending for the causal mask to mean "earlier"), fs [B] → actions [B, N, D]. fs feeds the
  /// frequency conditioning (and the step index for learned positions).
  torch::Tensor decode_at(const torch::Tensor& latents, const torch::Tensor& timestamps,
                          const torch::Tensor& fs);

  /// encode then decode at the same step times (timestamps [B, N] seconds when given, relative
  /// to each window's first step; else t / fs): reconstruction [B, N, D], latents [B, K, D_z].
  CatOutput forward(const torch::Tensor& actions, const torch::Tensor& fs,
                    const torch::Tensor& mask = {}, const torch::Tensor& timestamps = {});

  const CatConfig& config() const { return config_; }

 private:
  torch::Tensor check_fs(const torch::Tensor& fs, int64_t batch, const char* where) const;
  void check_latents(const torch::Tensor& latents) const;
  /// What the decoder needs besides the latents: everything that depends only on the step times,
  /// the rate and the weights (src/codec/cat_decoder_inputs.cpp).
  struct DecoderInputs {
    torch::Tensor queries;         ///< [B or 1, N, d] query tokens, rate embedding included
    torch::Tensor rate_embedding;  ///< [B or 1, 1, d] for the latent tokens; undefined = none
    nn::RotaryPositions rotary;    ///< F-RoPE positions of [latents ; queries], or none
    torch::Tensor mask;            ///< bool [B or 1, K+N, K+N]
    int64_t steps = 0;             ///< N
  };
  /// seconds [B, N], rate [B] in the model's dtype, mask bool [B or 1, K+N, K+N].
  DecoderInputs decoder_inputs(const torch::Tensor& seconds, const torch::Tensor& rate,
                               const torch::Tensor& mask);
  /// decode()'s inputs for one chunk of n steps at `fs` Hz, kept from the previous call when n,
  /// fs and the weights they depend on are the same (a control loop decodes at one rate), with
  /// the rotary table computed once. Only without grad mode (the cached tensors carry no graph).
  std::shared_ptr<const DecoderInputs> cached_decoder_inputs(int64_t n, const torch::Tensor& rate);
  /// The decoder on checked inputs: latents [B, K, D_z] → actions [B, N, D].
  torch::Tensor run_decoder(const torch::Tensor& latents, const DecoderInputs& inputs);
  /// (data pointer, version) of every parameter decoder_inputs reads: a changed weight changes
  /// this list.
  std::vector<std::pair<const void*, int64_t>> decoder_input_weights() const;
  /// Encoder positions [B, N] in seconds: the given timestamps relative to their first column,
  /// or step_seconds(n, rate) when undefined.
  torch::Tensor encoder_seconds(const torch::Tensor& timestamps, int64_t batch, int64_t n,
                                const torch::Tensor& rate) const;
  torch::TensorOptions tensor_options() const;

  CatConfig config_;
  // Encoder.
  torch::nn::Linear action_in_{nullptr};
  torch::Tensor registers_;                          // [K, d]
  torch::nn::Embedding encoder_positions_{nullptr};  // learned pos_encoding only
  nn::SinusoidalEmbedding encoder_freq_{nullptr};    // freq_conditioning only
  nn::Transformer encoder_{nullptr};
  nn::RMSNorm encoder_norm_{nullptr};
  torch::nn::Linear to_latent_{nullptr};
  // Decoder.
  torch::nn::Linear from_latent_{nullptr};
  torch::Tensor latent_slots_;                       // [K, d]
  torch::Tensor query_;                              // [d], the shared action embedding e
  nn::SinusoidalEmbedding query_time_{nullptr};      // query_time_embedding only
  torch::nn::Embedding decoder_positions_{nullptr};  // learned pos_encoding only
  nn::SinusoidalEmbedding decoder_freq_{nullptr};    // freq_conditioning only
  nn::Transformer decoder_{nullptr};
  nn::RMSNorm decoder_norm_{nullptr};
  torch::nn::Linear action_out_{nullptr};
  // cached_decoder_inputs: the last batch-1 inputs, their n, fs and weights.
  struct DecoderInputCache {
    int64_t n = 0;
    double fs = 0;
    std::vector<std::pair<const void*, int64_t>> weights;
    std::shared_ptr<const DecoderInputs> inputs;
  };
  std::mutex decoder_cache_mutex_;
  DecoderInputCache decoder_cache_;
};
TORCH_MODULE(CatModel);

}  // namespace trajcat::codec
