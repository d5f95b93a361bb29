#pragma once
/// "cat": the CAT tokenizer (codec/cat_tokenizer.h) behind the ActionCodec interface, so CAT is
/// compared with the baselines through the same calls (DESIGN.md §7).
///
///   auto cat = make_codec("cat", {{"preset", "small"}, {"num_latents", 4}});
///   cat->fit(chunks, {});                        // train_cat on the sampler's episodes
///   Code z = cat->encode(chunk, 30.0);           // values, shape {K, D_z}
///   data::Array2f a = cat->decode(z, 60.0, 60);
///   auto again = load_codec("cat.ckpt");         // also a plain train-tokenizer checkpoint
///
/// fit() runs train_cat (codec/cat_trainer.h) on a copy of the sampler's dataset with the
/// sampler's chunk rule (window_s or chunk_size), no held-out set, and the options below; the
/// defaults are the recipe measured in docs/results.md (latent_norm none, augment shift 0.5,
/// lr 1e-3 → 1e-5). FitOptions map onto CatTrainOptions: steps (default 2000), batch (default
/// 32), seed, threads, quiet; the checkpoint and metrics go to FitOptions::work_dir/cat.ckpt
/// (a temporary directory, removed afterwards, when work_dir is empty).
///
/// Code: continuous values, shape {K, D_z}. decode() of a code of another kind, size or shape
/// is a trajcat::Error.

#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"
#include "trajcat/codec/cat_config.h"

namespace trajcat::codec {

class CatTokenizer;

/// Settings of the CAT codec (the JSON make_codec("cat", ...) takes; unknown keys are errors).
struct CatCodecOptions {
  std::string preset = "small";  ///< tiny | small | paper (CatConfig::preset)
  int64_t num_latents = 4;       ///< K
  /// CatConfig fields set on top of the preset, after the recipe's {"latent_norm": "none"} and
  /// num_latents (so "config": {"latent_norm": "rms"} restores the default normalization).
  nlohmann::json config = nlohmann::json::object();
  double lr = 1e-3;            ///< AdamW peak learning rate
  double lr_min = 1e-5;        ///< end of the cosine schedule
  int64_t warmup = 200;        ///< warmup steps (at most a fifth of the steps is used)
  double weight_decay = 0.01;  ///< AdamW
  double augment_shift = 0.5;  ///< per-chunk level shift augmentation (normalized units)
  /// Units of delta action dimensions (CatTrainOptions::delta_units): "second" or "step". A
  /// codec file or tokenizer checkpoint that records none was fitted in "step".
  std::string delta_units = "second";
  /// Latent refinement on every encode (codec/latent_refine.h): Adam steps on each chunk's
  /// latents against its reconstruction, and their step size. An inference setting: it changes
  /// no fitted weight and can be set on a loaded codec (set_inference_options).
  int64_t refine_steps = 0;
  double refine_lr = 0.05;

  /// The model config for action dimension D (action_dim 0: left unset). Throws trajcat::Error
  /// on a bad preset or config field.
  CatConfig resolved_config(int64_t action_dim = 0) const;
  /// Throws trajcat::Error naming the option on an impossible value.
  void validate() const;
  nlohmann::json to_json() const;
  /// Defaults overridden by the keys present; throws trajcat::Error on a non-object, an unknown
  /// key, a wrong type or an invalid value.
  static CatCodecOptions from_json(const nlohmann::json& json);
};

class CatCodec final : public ActionCodec {
 public:
  explicit CatCodec(CatCodecOptions options = {});
  /// Wraps a trained tokenizer (fitted from the start).
  CatCodec(CatCodecOptions options, CatTokenizer tokenizer);
  ~CatCodec() override;
  /// Restores a codec from the sections save_state() wrote, or from a plain CAT tokenizer
  /// checkpoint (sections "format" {kind "trajcat.cat"}, "config", "normalizer", "model"; its
  /// options are read back from the config and the training options it records). Throws
  /// trajcat::Error naming the checkpoint and the section on any problem.
  static std::unique_ptr<CatCodec> from_checkpoint(const CheckpointReader& reader);

  std::string name() const override { return "cat"; }
  nlohmann::json options() const override { return options_.to_json(); }
  std::string label() const override;  ///< "cat K=4", "cat K=4 refine=20"

  void fit(data::ChunkSampler& chunks, const FitOptions& options) override;
  bool fitted() const override { return tokenizer_ != nullptr; }
  int64_t action_dim() const override;

  /// chunk [N, D] in data units at fs Hz → values {K, D_z}. Throws trajcat::Error before fit(),
  /// on fs ≤ 0 / not finite, N < 1, a wrong D or a non-finite value.
  Code encode(const data::Array2f& chunk, double fs) const override;
  /// values {K, D_z} → [n, D] in data units at t / fs. Throws trajcat::Error before fit(), on
  /// discrete tokens, a wrong size or shape, fs ≤ 0 or n < 1.
  data::Array2f decode(const Code& code, double fs, int64_t n) const override;

  /// Takes refine_steps and refine_lr only.
  void set_inference_options(const nlohmann::json& options) override;

  double code_size(double fs, int64_t n) const override;
  bool discrete() const override { return false; }

  const CatCodecOptions& cat_options() const { return options_; }
  /// The wrapped tokenizer. Throws trajcat::Error before fit().
  const CatTokenizer& tokenizer() const;

  /// Sections "cat.options", "cat.config", "cat.normalizer", "cat.training" and "cat.model"
  /// (the libtorch archive a CAT checkpoint holds). Public so tools and tests can embed a codec
  /// in their own checkpoints. Throws trajcat::Error before fit().
  void save_state(CheckpointWriter& writer) const override;

 private:
  CatCodecOptions options_;
  std::unique_ptr<CatTokenizer> tokenizer_;  ///< null until fitted or loaded
};

}  // namespace trajcat::codec
