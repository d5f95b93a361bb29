#pragma once
/// "vq": discrete tokens from a learned encoder with residual vector quantization (DESIGN.md §7,
/// VQ-VLA style). The network is codec/vq_model.h: CAT's continuous-time encoder / causal decoder
/// with an RVQ bottleneck (codec/residual_vq.h), so the code has the same size at every rate:
///
///   auto vq = make_codec("vq", {{"tokens", 4}, {"quantizers", 4}, {"codebook_size", 256}});
///   vq->fit(chunks, {});                         // 2000 AdamW steps, batch 64 by default
///   Code c = vq->encode(chunk, 25.0);            // tokens, shape {quantizers, tokens}
///   data::Array2f a = vq->decode(c, 50.0, 50);   // the same window at 50 Hz
///
/// Code: int32 indices in [0, codebook_size), row-major {Q, L}: row q holds level q of the L
/// latent vectors (level 0 coarsest). code_size() = Q · L tokens per chunk at any rate.
///
/// Decoding never throws on a token stream: tokens are read in that row-major order whatever
/// Code::shape says; ids outside [0, codebook_size) are clamped into it; a short stream leaves
/// the missing (finest) entries out, which decodes coarser; extra tokens are ignored. A
/// continuous code (values) is an error (wrong kind).
///
/// fit(): a quantile normalizer on every frame of the sampler's dataset, then `steps` AdamW
/// steps (warmup, cosine to lr_min, gradient clip 1) on batches from ChunkSampler::sample_batch
/// of loss = masked MSE(reconstruction) + beta · commitment. The codebooks are initialized by
/// k-means++ / Lloyd on the encoder outputs of a first sample of chunks, follow an EMA of their
/// assigned vectors, and dead codewords restart on batch vectors. FitOptions::work_dir is not
/// used (nothing is written during a fit).

#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"

namespace trajcat::codec {

/// Settings of the VQ codec (the JSON make_codec("vq", ...) takes; unknown keys are errors).
struct VqCodecOptions {
  int64_t tokens = 4;           ///< L latent vectors per chunk
  int64_t quantizers = 4;       ///< Q residual levels (depth)
  int64_t codebook_size = 256;  ///< C codewords per level
  int64_t dim = 8;              ///< size of each latent vector
  int64_t d_model = 64;         ///< transformer width
  int64_t heads = 4;            ///< attention heads (d_model / heads even)
  int64_t layers = 2;           ///< encoder and decoder blocks (each)
  double lr = 1e-3;             ///< AdamW peak learning rate
  double lr_min = 1e-5;         ///< end of the cosine schedule
  int64_t warmup = 100;         ///< linear warmup steps (at most a fifth of the steps is used)
  double weight_decay = 0.01;   ///< AdamW
  double beta = 0.25;           ///< commitment weight
  double decay = 0.99;          ///< codebook EMA decay

  /// Throws trajcat::Error naming the option on an impossible value.
  void validate() const;
  nlohmann::json to_json() const;
  /// Defaults overridden by the keys present; throws trajcat::Error on a non-object, an unknown
  /// key, a wrong type or an invalid value.
  static VqCodecOptions from_json(const nlohmann::json& json);
};

class VqCodec final : public ActionCodec {
 public:
  explicit VqCodec(VqCodecOptions options = {});
  ~VqCodec() override;
  /// Restores a codec from the sections save_state() wrote. Throws trajcat::Error naming the
  /// checkpoint and the section on any problem.
  static std::unique_ptr<VqCodec> from_checkpoint(const CheckpointReader& reader);

  std::string name() const override { return "vq"; }
  nlohmann::json options() const override { return options_.to_json(); }
  std::string label() const override;  ///< "vq L=4 Q=4x256"

  void fit(data::ChunkSampler& chunks, const FitOptions& options) override;
  bool fitted() const override;
  int64_t action_dim() const override;

  /// chunk [N, D] in data units at fs Hz → tokens {Q, L}. Throws trajcat::Error before fit(),
  /// on fs ≤ 0 / not finite, N < 1, a wrong D or a non-finite value.
  Code encode(const data::Array2f& chunk, double fs) const override;
  /// tokens → [n, D] in data units at t / fs (see the file comment for malformed streams).
  /// Throws trajcat::Error before fit(), on a continuous code, fs ≤ 0 or n < 1.
  data::Array2f decode(const Code& code, double fs, int64_t n) const override;

  double code_size(double, int64_t) const override {
    return static_cast<double>(options_.quantizers * options_.tokens);
  }
  bool discrete() const override { return true; }
  /// codebook_size: every level's ids share 0 .. codebook_size − 1.
  int64_t vocabulary() const override { return options_.codebook_size; }
  /// Exactly quantizers · tokens ids, each in [0, codebook_size).
  bool well_formed(const Code& code, double fs, int64_t n) const override;
  int64_t token_symbols(int32_t id) const override {
    return id >= 0 && id < options_.codebook_size ? 1 : 0;
  }
  int64_t code_symbols(double, int64_t) const override {
    return options_.quantizers * options_.tokens;
  }

  const VqCodecOptions& vq_options() const { return options_; }
  /// Summary of the last fit (steps, batch, final losses, wall seconds, codebook perplexity per
  /// level); null before fit().
  const nlohmann::json& training() const;

  /// Sections "vq.config" (options, action dimension), "vq.normalizer", "vq.model" (libtorch
  /// archive of the parameters and codebooks) and "vq.training". Public so tools and tests can
  /// embed a codec in their own checkpoints. Throws trajcat::Error before fit().
  void save_state(CheckpointWriter& writer) const override;

 private:
  struct State;
  VqCodecOptions options_;
  std::unique_ptr<State> state_;  ///< null until fitted or loaded
};

}  // namespace trajcat::codec
