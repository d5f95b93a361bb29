#pragma once
/// Training the CAT tokenizer (stage 1): `trajcat train-tokenizer` is a thin layer over this.
///
/// Data: every path is loaded (format detected) with the `episodes` selection; with `fs_mix`
/// each episode is resampled to every listed rate (default: native rates only). Held-out
/// episodes (`val_episodes` of `data`, or of the separate `val_data` files) are loaded the
/// same way. A quantile normalizer is fitted on the
/// training actions. Chunks are windows of `window_s` seconds (N = round(fs · window_s) per
/// rate) or a fixed `chunk`, sampled uniformly at random (one rate per batch).
/// Optimization: AdamW, linear warmup then cosine decay lr → lr_min, gradient clipping, loss
/// L_rec + λ·L_reg (codec/cat_loss.h), optionally an average of the weights (`ema`). Every
/// `val_every` steps: reconstruction metrics on the
/// held-out episodes at each rate. Every `checkpoint_every` steps and at the end: an atomic,
/// checksummed checkpoint at `out` holding config, normalizer, model, optimizer, sampler RNG
/// state and step; metrics go to `<out stem>.metrics.jsonl` beside it. `resume` continues from
/// `out` and gives the same result as training straight through (same threads).
/// Data parallel (`distributed`, docs/distributed.md): the same result as one process with the
/// same global batch, up to float rounding.
///
/// In-memory data: the second train_cat() takes the episodes themselves (e.g. the dataset an
/// ActionCodec is fitted on) instead of paths; everything after loading is the same.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/data/episode.h"

namespace trajcat::nn {
class Distributed;
}

namespace trajcat::codec {

struct CatTrainOptions {
  std::vector<std::string> data;  ///< dataset paths (any supported format)
  std::string out = "cat.ckpt";
  std::string preset = "small";
  nlohmann::json config_overrides = nlohmann::json::object();  ///< CatConfig fields to set
  double window_s = 1.0;       ///< chunk window in seconds (used when chunk == 0)
  int64_t chunk = 0;           ///< fixed chunk size N (0 = use window_s)
  std::vector<double> fs_mix;  ///< rates to resample every episode to (empty = native)
  /// Continuous-rate training (data/rate_range_sampler.h): each window at its own rate drawn
  /// log-uniformly from [fs_range_low, fs_range_high] Hz and resampled on the fly from the
  /// native episodes; 0/0 = off. Exclusive with fs_mix. The normalizer is fitted on the
  /// training episodes resampled to low, √(low·high) and high (delta dims scale with the rate).
  double fs_range_low = 0.0;
  double fs_range_high = 0.0;
  bool fs_range_per_batch = false;  ///< one drawn rate per batch instead of per window
  /// Units of delta action dimensions before the normalizer (data/rate_units.h): "second"
  /// (the default) divides by the step, a velocity, so a motion has the same value at every
  /// rate; "step" keeps the recorded per-step displacement (the default until 2026-12-23: runs
  /// made before record no key and read as "step"). Recorded in the checkpoint ("rate_units");
  /// a fine-tuning (--init) or resumed run keeps its checkpoint's units. No effect without
  /// delta dimensions.
  std::string delta_units = "second";
  /// How the training windows are shared among the `data` files: "none" (the default) draws
  /// every window alike, so a file weighs by its length (frames, or duration with fs_range);
  /// "files" gives every file an equal share, whatever its number and length of episodes
  /// (data/chunk_sampler.h, data/rate_range_sampler.h). Paths only: the in-memory train_cat
  /// refuses "files".
  std::string balance = "none";
  /// Rates the held-out episodes are validated at (empty: fs_mix, or with fs_range its low,
  /// √(low·high) and high, or else the native rates).
  std::vector<double> val_fs;
  /// Fine-tuning: start from this CAT checkpoint's config, weights and normalizer instead of a
  /// fresh model ("" = off). The action dimension must match; preset and config overrides
  /// must not be given (the architecture is the checkpoint's). The optimizer starts fresh.
  std::string init;
  double input_fs = 0.0;     ///< rate for sources that record none (0 = none)
  std::string episodes;      ///< training selection, e.g. "0-89" ("" = all)
  std::string val_episodes;  ///< held-out selection, e.g. "90-99" ("" = no validation)
  /// Held-out datasets (other files, e.g. another task); `val_episodes` selects inside them
  /// ("" = all). Empty: held-out episodes come from `data`.
  std::vector<std::string> val_data;
  // Defaults: the measured G1 recipe (docs/results.md, docs/tokenizer.md "Defaults").
  int64_t steps = 20000;
  int64_t batch = 64;
  double lr = 1e-3;
  double lr_min = 1e-5;
  int64_t warmup = 300;
  double weight_decay = 0.01;
  double grad_clip = 1.0;
  /// Random per-chunk, per-dimension offset in normalized units, uniform in ±augment_shift,
  /// added to the training chunks (0 = off). Validation is never augmented.
  double augment_shift = 0.5;
  /// Random per-chunk, per-dimension gain exp(u), u uniform in ±augment_scale, applied to each
  /// training chunk's motion about its mean before the shift (0 = off). 0.7: lower held-out
  /// error on G1 at every rate and on robosuite door at 10 and 20 Hz (docs/results.md).
  double augment_scale = 0.7;
  /// Probability per training chunk that its motion is turned by a random orthogonal mixing of
  /// its dimensions about its mean (codec/chunk_augment.h; after the gain, before the shift;
  /// 0 = off).
  double augment_rotate = 0.0;
  /// Exponential moving average of the weights, decay per step in [0, 1) (0 = off; warmed up
  /// by nn::average_decay). When on, validation and the checkpoint's "model" are the average
  /// and the checkpoint also keeps the optimizer's weights for --resume (codec/cat_checkpoint.h).
  double ema = 0.0;
  uint64_t seed = 0;
  int threads = 0;  ///< 0 = all cores
  /// Where the model trains: "cpu", "cuda" or "cuda:N" (nn/device.h). Not part of a run's
  /// identity: a run may resume on another device.
  std::string device = "cpu";
  bool resume = false;
  int64_t checkpoint_every = 500;
  int64_t val_every = 250;
  int64_t val_stride = 0;  ///< validation window stride (0 = N/2)
  int64_t stop_at = 0;     ///< stop after this step as if interrupted (0 = run to steps)
  bool quiet = false;      ///< no progress line
  /// Called after every step with its metrics record (the metrics file's line); returning
  /// false stops the run there as an interruption does: the checkpoint is written at that step
  /// (so --resume continues) and train_cat returns. Not part of the run's identity.
  std::function<bool(int64_t step, const nlohmann::json& record)> on_step;
  /// Data-parallel group (nn/distributed.h); null = this process alone. Every rank passes the
  /// same options; `batch` is the global batch, each rank computes its shard, rank 0 alone
  /// validates and writes the checkpoint and metrics. Not part of the checkpoint's identity, so
  /// a run resumes at another world size.
  std::shared_ptr<nn::Distributed> distributed;

  /// Throws trajcat::Error naming the option on impossible values. `require_data`: at least one
  /// path in `data` (false for the in-memory train_cat, which ignores the paths).
  void validate(bool require_data = true) const;
  nlohmann::json to_json() const;

 private:
  nlohmann::json to_json_common() const;
};

struct CatTrainResult {
  int64_t step = 0;
  double wall_s = 0.0;
  nlohmann::json last_validation;  ///< per rate metrics of the last validation, or null
  std::string metrics_path;
};

/// The rates train-tokenizer trains at when no rate option is given (the measured recipe,
/// docs/tokenizer.md): windows resampled to a rate drawn log-uniformly from 8–64 Hz, one rate
/// per batch. Sets fs_range_low/high and fs_range_per_batch; clears fs_mix.
void use_default_rate_range(CatTrainOptions& options);

/// The learning rate at `step` (0-based): linear warmup from lr/w to lr over w = min(warmup,
/// steps / 5) steps, then cosine from lr to lr_min at `steps`.
double cat_learning_rate(const CatTrainOptions& options, int64_t step);

/// Trains on the files of options.data (see the top of this file).
CatTrainResult train_cat(const CatTrainOptions& options);

/// Trains on in-memory episodes: `train` as given (any mix of rates; options.data, val_data,
/// episodes, val_episodes, fs_mix and input_fs are not used, so resample beforehand for a rate
/// mix) and `val` held out (no validation when it has no episodes). Chunking (window_s / chunk),
/// schedule, checkpoints at options.out, metrics and resume are those of the file-based entry
/// point; a resumed run must get the same number of episodes, frames and rates. Throws
/// trajcat::Error on invalid episodes (Dataset::validate), mismatched action dimensions or bad
/// options.
CatTrainResult train_cat(const CatTrainOptions& options, data::Dataset train,
                         data::Dataset val = {});

}  // namespace trajcat::codec
