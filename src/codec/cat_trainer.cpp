#include "trajcat/codec/cat_trainer.h"

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <torch/optim/adamw.h>
#include <torch/utils.h>

#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_loss_shard.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/codec/chunk_augment.h"
#include "trajcat/codec/chunk_tensors.h"
#include "trajcat/codec/recon_eval.h"
#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/rate_range_sampler.h"
#include "trajcat/data/resample.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/device.h"
#include "trajcat/nn/distributed.h"
#include "trajcat/nn/lr_schedule.h"
#include "trajcat/nn/trainer_scaffold.h"

namespace trajcat::codec {
namespace {

using nlohmann::json;

/// Loads every path with `selection`, resampled to each rate of `rates` (or native when empty).
/// `file_of`, when given, receives the index into `paths` of every episode.
data::Dataset load_training_set(const CatTrainOptions& o, const std::vector<std::string>& paths,
                                const std::string& selection, const std::vector<double>& rates,
                                std::vector<int64_t>* file_of = nullptr) {
  data::Dataset all;
  all.format = "mixed";
  for (size_t file = 0; file < paths.size(); ++file) {
    const std::string& path = paths[file];
    data::LoadOptions lo;
    lo.fs = o.input_fs;
    lo.episodes = data::EpisodeSelection::parse(selection);
    lo.load_observations = false;
    data::Dataset ds = data::load_dataset(path, lo);
    if (rates.empty()) {
      for (auto& e : ds.episodes) all.episodes.push_back(std::move(e));
    } else {
      for (double fs : rates) {
        data::Dataset r = data::resample(ds, fs);
        for (auto& e : r.episodes) all.episodes.push_back(std::move(e));
      }
    }
    if (file_of) file_of->resize(all.episodes.size(), static_cast<int64_t>(file));
  }
  all.source = paths.size() == 1 ? paths.front() : "training data";
  all.validate();
  return all;
}

/// Episodes of `ds` at rate fs.
data::Dataset at_rate(const data::Dataset& ds, double fs) {
  data::Dataset out;
  out.source = ds.source;
  out.format = ds.format;
  for (const auto& e : ds.episodes) {
    if (e.fs == fs) out.episodes.push_back(e);
  }
  return out;
}

bool uses_range(const CatTrainOptions& o) { return o.fs_range_low > 0 || o.fs_range_high > 0; }

/// The rates the held-out episodes are validated at (see CatTrainOptions::val_fs).
std::vector<double> validation_rates(const CatTrainOptions& o) {
  if (!o.val_fs.empty()) return o.val_fs;
  if (!o.fs_mix.empty()) return o.fs_mix;
  if (uses_range(o)) {
    return {o.fs_range_low, std::sqrt(o.fs_range_low * o.fs_range_high), o.fs_range_high};
  }
  return {};
}

/// Training batches: fixed windows of the (fs_mix) dataset, or continuous-rate windows.
class BatchSource {
 public:
  /// `balance_groups`: [E] a group id per training episode, each group an equal share of the
  /// windows (empty: every window alike).
  BatchSource(const CatTrainOptions& o, const data::ChunkSpec& spec, data::Dataset train,
              const std::vector<int64_t>& balance_groups) {
    if (uses_range(o)) {
      range_.emplace(std::move(train), o.window_s, data::RateRange{o.fs_range_low, o.fs_range_high},
                     o.fs_range_per_batch, o.seed, balance_groups);
    } else {
      fixed_.emplace(std::move(train), spec, o.seed, balance_groups);
    }
  }
  data::ChunkBatch next(int64_t batch) {
    return range_ ? range_->sample_batch(batch) : fixed_->sample_batch(batch);
  }
  /// This rank's shard of a globally drawn batch of `batch` windows: every rank draws the same
  /// windows (the sampler state stays world-size independent) and keeps rows shard(batch).
  data::ChunkBatch next_shard(int64_t batch, const nn::Distributed& dist) {
    std::vector<data::Chunk> kept;
    if (range_) {
      std::vector<data::Chunk> all = range_->sample_chunks(batch);
      const auto [lo, hi] = dist.shard(batch);
      for (int64_t i = lo; i < hi; ++i) kept.push_back(std::move(all[static_cast<size_t>(i)]));
      return data::make_padded_batch(kept, range_->dataset().episodes.front().action_kinds);
    }
    for (int64_t i : dist.keep_shard(fixed_->sample_indices(batch))) {
      kept.push_back(fixed_->chunk_at(i));
    }
    return data::make_batch(kept);
  }
  std::string state() const { return range_ ? range_->state() : fixed_->state(); }
  void set_state(const std::string& s) { range_ ? range_->set_state(s) : fixed_->set_state(s); }
  const data::Dataset& dataset() const { return range_ ? range_->dataset() : fixed_->dataset(); }

 private:
  std::optional<data::ChunkSampler> fixed_;
  std::optional<data::RateRangeSampler> range_;
};

/// The rate units of a fresh run: per-second delta dimensions with --delta-units second.
data::RateUnits fresh_rate_units(const CatTrainOptions& o, const data::Dataset& train) {
  if (o.delta_units != "second") return {};
  const data::Episode& first = train.episodes.front();
  for (const auto& e : train.episodes) {
    for (int64_t d = 0; d < first.action_dim(); ++d) {
      TRAJCAT_CHECK(e.kind(d) == first.kind(d),
                    "--delta-units second: {} has action kind '{}' in dimension {}, {} has '{}'",
                    e.where(), data::to_string(e.kind(d)), d, first.where(),
                    data::to_string(first.kind(d)));
    }
  }
  return data::RateUnits::per_second(first.action_kinds, first.action_dim());
}

/// The normalizer of a fresh run: fitted on the training actions in `units` at their own rates
/// (with fs_range, on the episodes resampled to the range's ends and geometric middle).
data::Normalizer fit_normalizer(const CatTrainOptions& o, const data::Dataset& train,
                                const data::RateUnits& units) {
  if (!uses_range(o)) {
    if (units.identity()) return data::Normalizer::fit(train);
    std::vector<data::Array2f> scaled;
    for (const auto& e : train.episodes) {
      scaled.push_back(e.actions);
      units.to_rate_free(scaled.back().values.data(), e.num_frames(), e.action_dim(), e.fs);
    }
    std::vector<const data::Array2f*> arrays;
    for (const auto& a : scaled) arrays.push_back(&a);
    return data::Normalizer::fit(arrays);
  }
  data::Dataset spread;
  for (double fs : {o.fs_range_low, std::sqrt(o.fs_range_low * o.fs_range_high), o.fs_range_high}) {
    for (const auto& e : train.episodes) {
      spread.episodes.push_back(units.to_rate_free(data::resample(e, fs)));
    }
  }
  return data::Normalizer::fit(spread);
}

data::ChunkSpec chunk_spec(const CatTrainOptions& o) {
  data::ChunkSpec spec;
  spec.window_s = o.window_s;
  if (o.chunk > 0) spec.chunk_size = o.chunk;
  return spec;
}

CatConfig build_config(const CatTrainOptions& o, int64_t action_dim) {
  json merged = CatConfig::preset(o.preset).to_json();
  // The training recipe's default (docs/tokenizer.md): unit-RMS latents trained markedly worse
  // on synthetic data and on G1 (docs/cat-model.md, docs/results.md); --set latent_norm=rms
  // restores them.
  merged["latent_norm"] = "none";
  // Latent tokens anchored across the window under F-RoPE: 2.6x lower held-out error on G1 at
  // the same steps (docs/results.md, "CAT quality on G1"). A fixed-step --chunk spans a
  // different time at every rate, so it keeps the paper's unanchored latents.
  if (o.chunk == 0 && o.window_s > 0) merged["latent_span_s"] = o.window_s;
  // No log(fs) embedding: with F-RoPE at real seconds it only hurt, 1.8x the held-out error at
  // every rate and 2x beyond the trained range (docs/results.md, the rate study).
  merged["freq_conditioning"] = false;
  for (const auto& [key, value] : o.config_overrides.items()) merged[key] = value;
  merged["action_dim"] = action_dim;
  CatConfig config = CatConfig::from_json(merged);
  config.validate();
  if (config.pos_encoding == PosEncoding::kLearned) {
    // Learned positions index steps: the largest chunk must fit.
    TRAJCAT_CHECK(o.chunk <= config.max_length, "--chunk {} exceeds max_length {}", o.chunk,
                  config.max_length);
  }
  return config;
}

json validation_json(const std::vector<ReconMetrics>& metrics) {
  json per_rate = json::array();
  for (const auto& m : metrics) per_rate.push_back(m.to_json());
  return per_rate;
}

/// The options that must not change between a run and its resumption.
json identity_of(const CatTrainOptions& o) {
  json j = o.to_json();
  for (const char* volatile_key : {"resume", "stop_at", "threads", "quiet", "checkpoint_every",
                                   "val_every", "out", "val_fs"}) {
    j.erase(volatile_key);
  }
  return j;
}

}  // namespace

void CatTrainOptions::validate(bool require_data) const {
  TRAJCAT_CHECK(!require_data || !data.empty(), "no training data given (--data PATH...)");
  TRAJCAT_CHECK(!out.empty(), "no output checkpoint given (--out)");
  TRAJCAT_CHECK(chunk > 0 || (std::isfinite(window_s) && window_s > 0),
                "--window {} s: the window must be a positive number of seconds", window_s);
  TRAJCAT_CHECK(chunk >= 0, "--chunk {}: must be positive", chunk);
  for (double fs : fs_mix) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--fs-mix: rate {} Hz is not a positive number", fs);
  }
  if (fs_range_low > 0 || fs_range_high > 0) {
    data::RateRange{fs_range_low, fs_range_high}.validate();
    TRAJCAT_CHECK(fs_mix.empty(), "--fs-range and --fs-mix exclude each other: give one");
    TRAJCAT_CHECK(chunk == 0, "--fs-range needs a window in seconds (--window), not --chunk");
  }
  TRAJCAT_CHECK(!fs_range_per_batch || fs_range_low > 0, "--fs-range-per-batch needs --fs-range");
  TRAJCAT_CHECK(delta_units == "step" || delta_units == "second",
                "--delta-units '{}': expected 'step' or 'second'", delta_units);
  TRAJCAT_CHECK(balance == "none" || balance == "files",
                "--balance '{}': expected 'none' or 'files'", balance);
  for (double fs : val_fs) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--val-fs: rate {} Hz is not a positive number", fs);
  }
  TRAJCAT_CHECK(input_fs == 0.0 || (std::isfinite(input_fs) && input_fs > 0),
                "--fs {}: impossible rate", input_fs);
  TRAJCAT_CHECK(steps >= 1, "--steps {}: must be at least 1", steps);
  TRAJCAT_CHECK(batch >= 1, "--batch {}: must be at least 1", batch);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0, "--lr {}: must be positive", lr);
  TRAJCAT_CHECK(std::isfinite(lr_min) && lr_min >= 0 && lr_min <= lr,
                "--lr-min {}: must be in [0, lr = {}]", lr_min, lr);
  TRAJCAT_CHECK(warmup >= 0, "--warmup {}: must be ≥ 0", warmup);
  TRAJCAT_CHECK(grad_clip > 0, "gradient clip {} must be positive", grad_clip);
  TRAJCAT_CHECK(std::isfinite(augment_shift) && augment_shift >= 0,
                "--augment-shift {}: must be ≥ 0", augment_shift);
  TRAJCAT_CHECK(std::isfinite(augment_scale) && augment_scale >= 0 && augment_scale <= 3,
                "--augment-scale {}: the log-gain range must be in [0, 3]", augment_scale);
  TRAJCAT_CHECK(std::isfinite(augment_rotate) && augment_rotate >= 0 && augment_rotate <= 1,
                "--augment-rotate {}: a probability must be in [0, 1]", augment_rotate);
  TRAJCAT_CHECK(std::isfinite(ema) && ema >= 0 && ema < 1,
                "--ema {}: the averaging decay must be in [0, 1) (0 = off)", ema);
  TRAJCAT_CHECK(checkpoint_every >= 1, "--checkpoint-every {}: must be at least 1",
                checkpoint_every);
  TRAJCAT_CHECK(val_every >= 1, "--val-every {}: must be at least 1", val_every);
  TRAJCAT_CHECK(stop_at >= 0, "--stop-at {}: must be ≥ 0", stop_at);
  TRAJCAT_CHECK(threads >= 0, "--threads {}: must be ≥ 0", threads);
  nn::parse_device(device);
  TRAJCAT_CHECK(config_overrides.is_object(), "config overrides must be a JSON object");
}

json CatTrainOptions::to_json() const {
  json j = to_json_common();
  // Only when set, so checkpoints written before these options existed still resume.
  if (fs_range_low > 0 || fs_range_high > 0) {
    j["fs_range"] = {fs_range_low, fs_range_high};
    j["fs_range_per_batch"] = fs_range_per_batch;
  }
  if (!val_fs.empty()) j["val_fs"] = val_fs;
  if (!init.empty()) j["init"] = init;
  if (ema > 0) j["ema"] = ema;
  if (augment_scale > 0) j["augment_scale"] = augment_scale;
  if (augment_rotate > 0) j["augment_rotate"] = augment_rotate;
  if (delta_units != "step") j["delta_units"] = delta_units;
  if (balance != "none") j["balance"] = balance;
  return j;
}

/// The one list of CatTrainOptions' fields every run records (core/field_list.h); to_json adds
/// the newer ones only when set.
template <class Self, class Fields>
static fields::For<Self, CatTrainOptions> visit_fields(Self& o, Fields& f) {
  f("data", o.data);
  f("val_data", o.val_data);
  f("out", o.out);
  f("preset", o.preset);
  f("config_overrides", o.config_overrides);
  f("window_s", o.window_s);
  f("chunk", o.chunk);
  f("fs_mix", o.fs_mix);
  f("input_fs", o.input_fs);
  f("episodes", o.episodes);
  f("val_episodes", o.val_episodes);
  f("augment_shift", o.augment_shift);
  f("val_every", o.val_every);
  f("val_stride", o.val_stride);
  nn::visit_common_training_fields(o, f);
}

json CatTrainOptions::to_json_common() const { return fields::to_json(*this); }

void use_default_rate_range(CatTrainOptions& o) {
  o.fs_mix.clear();
  o.fs_range_low = 8.0;
  o.fs_range_high = 64.0;
  o.fs_range_per_batch = true;
}

double cat_learning_rate(const CatTrainOptions& o, int64_t step) {
  // Warmup takes at most a fifth of the run, so the default 300 also suits short runs.
  return nn::warmup_cosine_lr(step, o.steps, std::min(o.warmup, o.steps / 5), o.lr, o.lr_min);
}

namespace {

/// The checkpoint a fine-tuning run starts from, checked against the new data.
LoadedCat load_init(const CatTrainOptions& o, int64_t action_dim) {
  LoadedCat loaded = load_cat_checkpoint(o.init);
  TRAJCAT_CHECK(loaded.config.action_dim == action_dim,
                "--init '{}': the tokenizer has action dimension {}, the training data {}", o.init,
                loaded.config.action_dim, action_dim);
  TRAJCAT_CHECK(o.config_overrides.empty(),
                "--init '{}': the architecture is the checkpoint's; drop --set/--K/--lambda-reg "
                "({})",
                o.init, o.config_overrides.dump());
  return loaded;
}

/// Everything a run trains and records: built by build_run, advanced by train_step.
struct TrainingRun {
  CatConfig config;
  data::Normalizer normalizer;
  data::RateUnits rate_units;  ///< the units the normalizer applies to
  CatModel model{nullptr};     ///< the weights the optimizer updates
  CatModel average{nullptr};   ///< their moving average (options.ema), or null
  std::unique_ptr<torch::optim::AdamW> optimizer;
  std::unique_ptr<BatchSource> sampler;
  std::vector<double> rates;  ///< recorded training rates (empty with fs_range)
  bool from_init = false;
  int64_t step = 0;
  int64_t parameters = 0;
};

/// Model (from --init or fresh, seeded), optimizer and batch source of a new run
/// (`balance_groups`: see BatchSource).
TrainingRun build_run(const CatTrainOptions& o, data::Dataset train,
                      const std::vector<int64_t>& balance_groups) {
  TrainingRun run;
  const int64_t action_dim = train.action_dim();
  std::optional<LoadedCat> init;
  if (!o.init.empty()) init = load_init(o, action_dim);
  run.from_init = init.has_value();
  run.config = init ? init->config : build_config(o, action_dim);
  run.rate_units = init ? init->rate_units : fresh_rate_units(o, train);
  run.normalizer = init ? init->normalizer : fit_normalizer(o, train, run.rate_units);
  run.model = nn::build_seeded(o.seed, [&] { return CatModel(run.config); });
  if (init) nn::copy_parameters(*init->model, *run.model);
  if (o.ema > 0) {
    run.average = nn::build_seeded(o.seed, [&] { return CatModel(run.config); });
    nn::copy_parameters(*run.model, *run.average);
  }
  const c10::Device device = nn::parse_device(o.device);
  run.model->to(device);  // built and seeded on the CPU, so every device starts alike
  if (run.average) run.average->to(device);
  run.optimizer = std::make_unique<torch::optim::AdamW>(
      run.model->parameters(), torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  run.rates = uses_range(o) ? std::vector<double>() : train.rates();  // a range: fs_range
  run.sampler = std::make_unique<BatchSource>(o, chunk_spec(o), std::move(train), balance_groups);
  for (const auto& p : run.model->parameters()) run.parameters += p.numel();
  return run;
}

/// --resume: weights, optimizer, sampler state, step and normalizer from o.out, which must
/// have been trained with the same identity and config.
void resume_run(const CatTrainOptions& o, const json& identity, TrainingRun& run) {
  LoadedCat loaded = load_cat_checkpoint(o.out);
  const json recorded = loaded.training.is_object()
                            ? loaded.training.value("identity", json::object())
                            : json::object();
  if (recorded.is_object()) {
    // Its own message names the flag that resumes it. Runs that record none were "step".
    const std::string units = recorded.value("delta_units", "step");
    TRAJCAT_CHECK(units == o.delta_units,
                  "--resume: '{}' was trained with --delta-units {}, not {}; pass --delta-units {} "
                  "to resume it",
                  o.out, units, o.delta_units, units);
  }
  const nn::ResumePoint point = nn::check_resume(o.out, loaded.training, identity,
                                                 loaded.config.to_json(), run.config.to_json());
  if (run.average) {
    // "model" holds the average; the optimizer's weights are "training_model".
    TRAJCAT_CHECK(!loaded.training_model.is_empty(),
                  "cannot resume '{}': it has no 'training_model' section (not written by a run "
                  "with --ema)",
                  o.out);
    nn::copy_parameters(*loaded.training_model, *run.model);
    nn::copy_parameters(*loaded.model, *run.average);
  } else {
    nn::copy_parameters(*loaded.model, *run.model);
  }
  nn::load_optimizer_state(loaded.optimizer_state, *run.optimizer, o.out);
  run.sampler->set_state(point.sampler_state);
  run.step = point.step;
  run.normalizer = loaded.normalizer;
  run.rate_units = loaded.rate_units;
  if (!o.quiet) spdlog::info("resumed '{}' at step {}", o.out, run.step);
}

/// The checkpoint's training section: what resume and `trajcat info` read.
json training_json(const CatTrainOptions& o, const json& identity, const TrainingRun& run,
                   const json& last_validation) {
  json j{{"step", run.step},
         {"options", o.to_json()},
         {"identity", identity},
         {"sampler_state", run.sampler->state()},
         {"rates", run.rates},
         {"window_s", o.window_s},
         {"chunk", o.chunk},
         {"train_episodes", run.sampler->dataset().episodes.size()},
         {"train_frames", run.sampler->dataset().num_frames()},
         {"parameters", run.parameters},
         {"last_validation", last_validation}};
  if (uses_range(o)) j["fs_range"] = {o.fs_range_low, o.fs_range_high};
  if (run.from_init) j["init"] = o.init;
  return j;
}

/// The weights the tokenizer is used with: the average when there is one.
CatModel& used_model(TrainingRun& run) { return run.average ? run.average : run.model; }

/// Held-out reconstruction at every validation rate (null without held-out episodes).
json validate_run(const CatTrainOptions& o, TrainingRun& run, const data::Dataset& val) {
  if (val.episodes.empty()) return nullptr;
  const data::ChunkSpec spec = chunk_spec(o);
  std::vector<ReconMetrics> per_rate;
  for (double fs : val.rates()) {
    data::Dataset at = at_rate(val, fs);
    const int64_t n = spec.steps_at(fs);
    per_rate.push_back(
        evaluate_reconstruction(used_model(run), run.normalizer, at, spec,
                                o.val_stride > 0 ? o.val_stride : std::max<int64_t>(1, n / 2),
                                /*batch_size=*/256, run.rate_units));
  }
  return validation_json(per_rate);
}

void log_validation(int64_t step, const json& validation) {
  std::string summary;
  for (const auto& m : validation) {
    summary += fmt::format(" {:g}Hz {:.5f}", m["fs"].get<double>(), m["nmse"].get<double>());
  }
  spdlog::info("step {} validation nmse:{}", step, summary);
}

/// One optimizer step on this rank's shard of a global batch; returns the step's metrics.
json train_step(const CatTrainOptions& o, nn::Distributed& dist, TrainingRun& run) {
  const double lr = cat_learning_rate(o, run.step);
  nn::set_learning_rate(*run.optimizer, lr);
  // Every rank draws the global batch and keeps its shard (all of it at world size 1).
  ChunkTensors batch =
      to_tensors(run.sampler->next_shard(o.batch, dist), run.normalizer, run.rate_units);
  const AugmentDraw draw{o.seed, run.step, o.batch, dist.shard(o.batch).first};
  if (o.augment_scale > 0) augment_scale(batch, o.augment_scale, draw);
  if (o.augment_rotate > 0) augment_rotate(batch, o.augment_rotate, draw);
  if (o.augment_shift > 0) augment_shift(batch, o.augment_shift, draw);
  batch = to_device(batch, nn::module_device(*run.model));
  CatOutput out = run.model->forward(batch.actions, batch.fs, batch.mask, batch.times);
  CatLoss loss = cat_loss_shard(run.config, dist, o.batch, out.reconstruction, out.latents,
                                batch.actions, batch.mask);
  nn::clear_gradients(*run.optimizer);
  loss.total.backward();
  std::vector<double> rec_sum{loss.reconstruction.item<double>()};
  dist.sum_gradients(run.model->parameters(), &rec_sum);  // world size 1: nothing
  const double grad_norm = nn::clip_and_step(*run.optimizer, o.grad_clip);
  if (run.average) {
    nn::update_parameter_average(*run.model, *run.average, nn::average_decay(o.ema, run.step));
  }
  ++run.step;

  const double rec = rec_sum[0];
  const double reg = loss.dispersive.item<double>();
  const double total = dist.active() ? rec + run.config.lambda * reg : loss.total.item<double>();
  TRAJCAT_CHECK(std::isfinite(total), "training diverged at step {}: loss is {}", run.step, total);
  return {{"step", run.step},
          {"loss", total},
          {"rec", rec},
          {"reg", reg},
          {"lr", lr},
          {"grad_norm", grad_norm},
          {"fs", batch.fs[0].item<double>()}};
}

/// The training loop shared by both entry points. `identity` is what a resumed run must match;
/// `balance_groups` as BatchSource's.
CatTrainResult run_training(const CatTrainOptions& o, data::Dataset train, const data::Dataset& val,
                            const std::vector<int64_t>& balance_groups, json identity,
                            std::chrono::steady_clock::time_point wall_start) {
  const std::shared_ptr<nn::Distributed> dist =
      o.distributed ? o.distributed : nn::Distributed::single();
  if (!o.quiet) {
    spdlog::info("training data: {} episodes, {} frames, action dim {}, rates {}; held out: {}",
                 train.episodes.size(), train.num_frames(), train.action_dim(),
                 fmt::join(train.rates(), "/"),
                 val.episodes.empty() ? std::string("none")
                                      : fmt::format("{} episodes", val.episodes.size()));
  }
  TrainingRun run = build_run(o, std::move(train), balance_groups);
  if (o.resume) resume_run(o, identity, run);
  dist->broadcast(run.model->parameters());  // every rank starts from rank 0's weights
  nn::TrainingLoop loop({"train-tokenizer", o.out, o.steps, o.stop_at, o.checkpoint_every, o.resume,
                         run.step, o.quiet, dist->is_main()});
  json last_val = nullptr;
  run.model->train();
  while (run.step < loop.last()) {
    json record = train_step(o, *dist, run);
    const int64_t step = run.step;
    const bool validate = step % o.val_every == 0 || step == o.steps;
    const bool save = loop.checkpoint_due(step);
    if (validate && dist->is_main()) {
      last_val = validate_run(o, run, val);
      if (!last_val.is_null()) {
        record["val"] = last_val;
        if (!o.quiet) log_validation(step, last_val);
      }
    }
    loop.log(step, record,
             {{"loss", record["loss"].get<double>()},
              {"rec", record["rec"].get<double>()},
              {"reg", record["reg"].get<double>()},
              {"lr", record["lr"].get<double>()}});
    const bool stop = o.on_step && !o.on_step(step, record);
    if ((save || stop) && dist->is_main()) {
      save_cat_checkpoint(o.out, run.config, run.normalizer, used_model(run), run.optimizer.get(),
                          training_json(o, identity, run, last_val),
                          run.average ? run.model.get() : nullptr, run.rate_units);
    }
    if (validate || save || stop) dist->wait_for_main();  // rank 0 validated/saved
    if (stop) break;
  }
  loop.finish();

  CatTrainResult result;
  result.step = run.step;
  result.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.last_validation = last_val;
  result.metrics_path = loop.metrics_path();
  return result;
}

/// Fine-tuning keeps the initial tokenizer's delta units (its normalizer is in them), so the
/// run is recorded in those units whatever --delta-units says; runs that record none were
/// "step".
CatTrainOptions with_init_units(const CatTrainOptions& o) {
  if (o.init.empty()) return o;
  const json training = load_cat_checkpoint(o.init).training;
  const json options = training.is_object() ? training.value("options", json::object()) : json();
  CatTrainOptions adopted = o;
  adopted.delta_units =
      options.is_object() ? options.value("delta_units", std::string("step")) : "step";
  if (adopted.delta_units != o.delta_units && !o.quiet) {
    spdlog::info("--init '{}': fine-tuning keeps its delta units, {} (not --delta-units {})",
                 o.init, adopted.delta_units, o.delta_units);
  }
  return adopted;
}

}  // namespace

CatTrainResult train_cat(const CatTrainOptions& options) {
  const CatTrainOptions o = with_init_units(options);
  o.validate();
  nn::set_training_threads(o.threads);
  auto wall_start = std::chrono::steady_clock::now();
  std::vector<int64_t> file_of;  // stays empty unless the files are balanced
  data::Dataset train =
      load_training_set(o, o.data, o.episodes, o.fs_mix, o.balance == "files" ? &file_of : nullptr);
  data::Dataset val;
  if (!o.val_data.empty()) {
    val = load_training_set(o, o.val_data, o.val_episodes, validation_rates(o));
  } else if (!o.val_episodes.empty()) {
    val = load_training_set(o, o.data, o.val_episodes, validation_rates(o));
  }
  return run_training(o, std::move(train), val, file_of, identity_of(o), wall_start);
}

CatTrainResult train_cat(const CatTrainOptions& options, data::Dataset train, data::Dataset val) {
  const CatTrainOptions o = with_init_units(options);
  o.validate(/*require_data=*/false);
  nn::set_training_threads(o.threads);
  auto wall_start = std::chrono::steady_clock::now();
  TRAJCAT_CHECK(!train.episodes.empty(), "no training episodes given");
  TRAJCAT_CHECK(o.balance == "none",
                "balance '{}': in-memory training data has no files to balance", o.balance);
  if (train.source.empty()) train.source = "in-memory training data";
  train.validate();
  if (!val.episodes.empty()) {
    val.validate();
    TRAJCAT_CHECK(val.action_dim() == train.action_dim(),
                  "held-out episodes have {} action dimensions, the training episodes {}",
                  val.action_dim(), train.action_dim());
  }
  // Paths say nothing about in-memory data: a resumed run must also see the same episodes.
  json identity = identity_of(o);
  identity["memory_data"] = {{"episodes", train.episodes.size()},
                             {"frames", train.num_frames()},
                             {"rates", train.rates()},
                             {"val_episodes", val.episodes.size()}};
  return run_training(o, std::move(train), val, {}, std::move(identity), wall_start);
}

}  // namespace trajcat::codec
