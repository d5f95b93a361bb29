#pragma once
/// A trained CAT tokenizer for inference: encode action chunks in the data's own units at any
/// control rate into K continuous latent tokens, decode latents back at any rate, length or
/// explicit timestamps. Normalization with the checkpoint's statistics happens inside, so
/// callers always see actions in the units of their dataset: delta dimensions are first put in
/// per-second units at the chunk's rate when the checkpoint says so (data/rate_units.h; the
/// nominal fs for encode_at / decode_at), then normalized, and the way back on decode.
///
///   CatTokenizer cat = CatTokenizer::load("cat.ckpt");
///   at::Tensor z = cat.encode(chunk, 30.0);          // chunk [N, D] at 30 Hz → z [K, D_z]
///   data::Array2f a60 = cat.decode(z, 60.0, 60);     // the same second at 60 Hz → [60, D]
///   at::Tensor zj = cat.encode_at(log, times, 1000); // jittered steps at their own times
///
/// All methods run without gradients in eval mode and throw trajcat::Error on bad arguments
/// (rate ≤ 0, N = 0, wrong action or latent dimension, mismatched batch). The model runs on the
/// device given at load ("cpu" by default, nn/device.h); inputs may be on any device and every
/// tensor returned is on the CPU.

#include <cstdint>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/latent_refine.h"
#include "trajcat/data/array.h"

namespace trajcat::codec {

class CatTokenizer {
 public:
  static CatTokenizer load(const std::string& path, const std::string& device = "cpu");
  explicit CatTokenizer(LoadedCat loaded, std::string path = "");

  const CatConfig& config() const { return loaded_.config; }
  const data::Normalizer& normalizer() const { return loaded_.normalizer; }
  /// The units the normalizer applies to (identity: as recorded).
  const data::RateUnits& rate_units() const { return loaded_.rate_units; }
  const nlohmann::json& training() const { return loaded_.training; }
  int64_t parameter_count() const { return loaded_.parameter_count; }
  int64_t num_latents() const { return loaded_.config.num_latents; }
  int64_t latent_dim() const { return loaded_.config.resolved_latent_dim(); }
  int64_t action_dim() const { return loaded_.config.action_dim; }
  /// Chunk length the tokenizer was trained for at rate fs: round(fs · window_s), or the fixed
  /// chunk size it was trained with.
  int64_t steps_for(double fs) const;

  /// Latent refinement applied by every encode call (codec/latent_refine.h; steps 0, the
  /// default, returns the encoder's latents). An inference setting, not saved with the model.
  /// Throws trajcat::Error on bad options.
  void set_refinement(const LatentRefineOptions& refine);
  const LatentRefineOptions& refinement() const { return refine_; }

  /// chunk [N, D] in data units at rate fs (Hz) → latents [K, D_z] (float32, CPU).
  at::Tensor encode(const data::Array2f& chunk, double fs) const;
  /// actions [B, N, D] in data units, fs [B] Hz, mask [B, N] (nonzero = real step; undefined =
  /// all real) → latents [B, K, D_z].
  at::Tensor encode_batch(const at::Tensor& actions, const at::Tensor& fs,
                          const at::Tensor& mask = {}) const;

  /// chunk [N, D] in data units whose step i was recorded at times[i] seconds (finite, any
  /// offset: the encoder uses times[i] − times[0]; a jittered log needs no resampling), fs the
  /// nominal rate (frequency conditioning) → latents [K, D_z]. times = i / fs gives encode().
  /// Throws trajcat::Error when len(times) ≠ N or a time is not finite.
  at::Tensor encode_at(const data::Array2f& chunk, const std::vector<double>& times,
                       double fs) const;
  /// actions [B, N, D] in data units, timestamps [B, N] seconds, fs [B] Hz, mask [B, N] →
  /// latents [B, K, D_z].
  at::Tensor encode_at_batch(const at::Tensor& actions, const at::Tensor& timestamps,
                             const at::Tensor& fs, const at::Tensor& mask = {}) const;

  /// latents [K, D_z] → actions [n, D] in data units at the step times t / fs, t < n.
  data::Array2f decode(const at::Tensor& latents, double fs, int64_t n) const;
  /// latents [B, K, D_z], fs [B] → actions [B, n, D] in data units.
  at::Tensor decode_batch(const at::Tensor& latents, const at::Tensor& fs, int64_t n) const;
  /// latents [K, D_z] → actions [len(timestamps), D] at the given times in seconds from the
  /// chunk start; fs is the rate to condition on.
  data::Array2f decode_at(const at::Tensor& latents, const std::vector<double>& timestamps,
                          double fs) const;
  /// latents [B, K, D_z], timestamps [B, N] seconds, fs [B] → actions [B, N, D].
  at::Tensor decode_at_batch(const at::Tensor& latents, const at::Tensor& timestamps,
                             const at::Tensor& fs) const;

  /// (De)normalization of a float tensor [..., D] with the checkpoint's statistics alone (no
  /// rate units), into a new CPU tensor.
  at::Tensor normalize(const at::Tensor& actions) const;
  at::Tensor denormalize(const at::Tensor& actions) const;
  /// Actions [B, N, D] in data units at rates fs [B] → the model's input: rate units, then the
  /// normalizer (a new CPU tensor). from_model_units is the inverse.
  at::Tensor to_model_units(const at::Tensor& actions, const at::Tensor& fs) const;
  at::Tensor from_model_units(const at::Tensor& values, const at::Tensor& fs) const;

  CatModel& model() { return model_; }
  /// Where the model runs.
  c10::Device device() const;

 private:
  LoadedCat loaded_;
  mutable CatModel model_{nullptr};  ///< shares loaded_.model; inference does not change it
  std::string path_;
  LatentRefineOptions refine_;
};

}  // namespace trajcat::codec
