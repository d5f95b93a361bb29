// trajcat train-tokenizer: trains the CAT tokenizer (codec/cat_trainer.h) on any datasets.

#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "device_flag.h"
#include "distributed_flags.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "training_checks.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/rate_range_sampler.h"
#include "trajcat/nn/distributed.h"

namespace trajcat::cli {
namespace {

struct TrainTokenizerArgs {
  codec::CatTrainOptions options;
  std::string fs_mix;
  std::string fs_range;
  std::string val_fs;
  double window = 1.0;
  std::vector<std::string> sets;
  int64_t k = -1;        // -1: from the preset
  double lambda = -1.0;  // -1: from the preset
  bool overwrite = false;
  DistributedFlags dist;
  bool native_rates = false;
};

/// The trainer options from the parsed flags: rates (the default range when none is given),
/// validation rates and config overrides.
void resolve_options(TrainTokenizerArgs& a) {
  auto& o = a.options;
  o.window_s = a.window;
  if (!a.fs_mix.empty()) o.fs_mix = parse_number_list(a.fs_mix, "--fs-mix");
  if (!a.fs_range.empty()) {
    const data::RateRange r = data::RateRange::parse(a.fs_range);
    o.fs_range_low = r.low;
    o.fs_range_high = r.high;
  }
  TRAJCAT_CHECK(!a.native_rates || (a.fs_mix.empty() && a.fs_range.empty()),
                "--native-rates excludes --fs-mix and --fs-range");
  if (!a.native_rates && a.fs_mix.empty() && a.fs_range.empty()) codec::use_default_rate_range(o);
  if (!a.val_fs.empty()) o.val_fs = parse_number_list(a.val_fs, "--val-fs");
  o.config_overrides = parse_overrides(a.sets);
  if (a.k >= 0) o.config_overrides["num_latents"] = a.k;
  if (a.lambda >= 0) o.config_overrides["lambda"] = a.lambda;
}

/// Refuses outputs that are inputs (data, held-out data, the --init checkpoint) and windows
/// that cannot fit in memory, before any work.
void check_before_training(const TrainTokenizerArgs& a) {
  const auto& o = a.options;
  std::vector<std::string> inputs = o.data;
  inputs.insert(inputs.end(), o.val_data.begin(), o.val_data.end());
  if (!o.init.empty()) inputs.push_back(o.init);  // fine-tuning never overwrites its start
  check_training_outputs(o.out, inputs, o.resume, a.overwrite);
  check_cat_memory(o);
}

void print_result(const codec::CatTrainResult& r, const std::string& out) {
  fmt::print("trained {} steps in {:.1f} s → {} (metrics: {})\n", r.step, r.wall_s, out,
             r.metrics_path);
  if (r.last_validation.is_null()) return;
  for (const auto& m : r.last_validation) {
    fmt::print("  held-out {:g} Hz: nmse {:.5f}, mae {:.5g}\n", m["fs"].get<double>(),
               m["nmse"].get<double>(), m["mae"].get<double>());
  }
}

void run_train_tokenizer(TrainTokenizerArgs& a) {
  resolve_options(a);
  check_before_training(a);
  auto& o = a.options;
  if (a.dist.launch(o.threads)) return;  // --nproc: the ranks did the work
  o.distributed = a.dist.connect();
  if (!o.distributed->is_main()) o.quiet = true;
  codec::CatTrainResult r = codec::train_cat(o);
  if (o.distributed->is_main()) print_result(r, o.out);
}

/// Data, chunking and rates.
void add_data_flags(CLI::App* cmd, TrainTokenizerArgs* a) {
  auto& o = a->options;
  cmd->add_option("--data", o.data, "dataset paths (LeRobot, zarr, HDF5, CSV)")->required();
  cmd->add_option("--out", o.out, "checkpoint to write (atomic, checksummed)")
      ->capture_default_str();
  cmd->add_option("--preset", o.preset, "tiny | small | paper")->capture_default_str();
  auto* window = cmd->add_option("--window", a->window, "chunk window in seconds (0.01 to 60)")
                     ->capture_default_str()
                     ->check(seconds(kMinWindowS, kMaxWindowS));
  cmd->add_option("--chunk", o.chunk, "fixed chunk size N instead of a window (1 to 100000)")
      ->excludes(window)
      ->check(count(1, kMaxChunkSteps));
  cmd->add_option("--fs-mix", a->fs_mix,
                  "rates (Hz) to resample every episode to, e.g. 10,16.7,25,50 (default: "
                  "--fs-range 8:64)")
      ->check(rate_list());
  cmd->add_option("--fs-range", a->fs_range,
                  "continuous rates LO:HI (Hz), e.g. 8:64: every training window gets its own "
                  "rate, drawn log-uniformly, resampled on the fly (excludes --fs-mix)");
  cmd->add_flag("--fs-range-per-batch", o.fs_range_per_batch,
                "with --fs-range: one drawn rate per batch instead of per window");
  cmd->add_flag("--native-rates", a->native_rates,
                "train at the episodes' native rates only (default without --fs-mix/--fs-range: "
                "--fs-range 8:64 --fs-range-per-batch)");
  cmd->add_option("--val-fs", a->val_fs,
                  "rates (Hz) to validate at (default: --fs-mix, the --fs-range ends and middle, "
                  "or native)")
      ->check(rate_list());
  cmd->add_option("--balance", o.balance,
                  "share of the training windows per --data file: none (every window alike, so "
                  "a file weighs by its length) or files (every file an equal share)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "files"}));
  cmd->add_option("--init", o.init,
                  "fine-tune: start from this CAT checkpoint (config, weights, normalizer)");
  cmd->add_option("--fs", o.input_fs, "rate of sources that record none")->check(rate_hz());
}

/// The optimizer's schedule, augmentations and weight averaging.
void add_schedule_flags(CLI::App* cmd, codec::CatTrainOptions& o) {
  cmd->add_option("--steps", o.steps, "optimizer steps")->capture_default_str()->check(count());
  cmd->add_option("--batch", o.batch, "chunks per step")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--lr", o.lr, "peak learning rate")->capture_default_str();
  cmd->add_option("--lr-min", o.lr_min, "final learning rate of the cosine schedule")
      ->capture_default_str();
  cmd->add_option("--warmup", o.warmup, "linear warmup steps")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--weight-decay", o.weight_decay, "AdamW weight decay")->capture_default_str();
  cmd->add_option("--delta-units", o.delta_units,
                  "units of delta action dimensions before the normalizer: second (divided by "
                  "the step: one scale at every rate) or step (as recorded, the default before "
                  "2026-12-23); --init and --resume keep the checkpoint's")
      ->capture_default_str()
      ->check(CLI::IsMember({"step", "second"}));
  cmd->add_option("--augment-shift", o.augment_shift,
                  "random per-chunk offset (normalized units, ±value) added to training chunks")
      ->capture_default_str();
  cmd->add_option("--augment-scale", o.augment_scale,
                  "random per-chunk gain exp(±value) on each training chunk's motion about its "
                  "mean (0 = off)")
      ->capture_default_str();
  cmd->add_option("--augment-rotate", o.augment_rotate,
                  "probability per training chunk of a random orthogonal mixing of its "
                  "dimensions about its mean (0 = off)")
      ->capture_default_str();
  cmd->add_option("--ema", o.ema,
                  "exponential moving average of the weights, decay per step in [0, 1) "
                  "(0 = off); the checkpoint holds the average")
      ->capture_default_str();
}

/// The model (preset fields), held-out data and the run's bookkeeping.
void add_model_and_run_flags(CLI::App* cmd, TrainTokenizerArgs* a) {
  auto& o = a->options;
  cmd->add_option("--lambda-reg", a->lambda,
                  "weight λ of the dispersive regularizer (default: preset, 0.1)");
  cmd->add_option("--K", a->k, "number of latent tokens (default: preset, 4)")
      ->check(count(1, 1024));
  cmd->add_option("--set", a->sets,
                  "config field override key=value, e.g. decoder_mask=full, pos_encoding=learned, "
                  "freq_conditioning=off, latent_norm=none, dispersive_distance=l2, eta=0.5");
  cmd->add_option("--episodes", o.episodes, "training episodes, e.g. 0-89 (default all)")
      ->check(episode_list());
  cmd->add_option("--val-episodes", o.val_episodes, "held-out episodes, e.g. 90-99")
      ->check(episode_list());
  cmd->add_option("--val-data", o.val_data,
                  "held-out datasets (other files); --val-episodes selects inside them");
  cmd->add_option("--val-every", o.val_every, "steps between validations")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--val-stride", o.val_stride, "validation window stride (default N/2)")
      ->check(count());
  cmd->add_option("--checkpoint-every", o.checkpoint_every, "steps between checkpoints")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd->add_option("--threads", o.threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  add_device_flag(*cmd, o.device);
  cmd->add_flag("--resume", o.resume, "continue from the checkpoint at --out");
  cmd->add_option("--stop-at", o.stop_at, "stop after this step, as if interrupted (then --resume)")
      ->check(count());
  cmd->add_flag("--quiet", o.quiet, "no progress output");
  add_overwrite_flag(*cmd, a->overwrite);
}

}  // namespace

void add_train_tokenizer_command(CLI::App& app) {
  auto a = std::make_shared<TrainTokenizerArgs>();
  CLI::App* cmd = app.add_subcommand("train-tokenizer", "Train the CAT action tokenizer");
  add_data_flags(cmd, a.get());
  add_schedule_flags(cmd, a->options);
  add_model_and_run_flags(cmd, a.get());
  a->dist.add_to(cmd);
  cmd->callback([a] { run_train_tokenizer(*a); });
}

}  // namespace trajcat::cli
