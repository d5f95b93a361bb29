#include "trajcat/eval/freq_sweep.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <thread>

#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_tokenizer_digest.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/codec/codec_fit.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/file_digest.h"
#include "trajcat/core/message_text.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/eval/closed_loop.h"
#include "trajcat/nn/device.h"
#include "trajcat/policy/policy.h"
#include "trajcat/policy/policy_trainer.h"
#include "trajcat/sim/collect.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Evaluation seeds start here (+ seed), far from the demonstration seeds (seed + i, i < 2·demos
/// + 10), so no evaluated scene was demonstrated.
constexpr uint64_t kEvalSeedOffset = 10000;

std::string rate_name(double fs) { return fmt::format("{:g}hz", fs); }

/// Step count recorded in a checkpoint's training section, or -1 when it cannot be read.
int64_t checkpoint_step(const std::string& path) {
  if (!fs::exists(path)) return -1;
  try {
    CheckpointReader reader = CheckpointReader::open(path);
    return reader.json("training").at("step").get<int64_t>();
  } catch (const std::exception&) {
    return -1;
  }
}

/// True when `path` is a dataset with exactly `episodes` episodes.
bool complete_demos(const std::string& path, int episodes) {
  if (!fs::exists(path)) return false;
  try {
    data::LoadOptions lo;
    lo.load_observations = false;
    return static_cast<int>(data::load_dataset(path, lo).episodes.size()) == episodes;
  } catch (const Error&) {
    return false;
  }
}

policy::PolicyTrainOptions policy_options(const FreqSweepOptions& o, const SweepCell& cell,
                                          const std::string& demo_file, const SweepCodecs& codecs,
                                          const std::string& path, bool one_thread) {
  policy::PolicyTrainOptions po;
  po.data = {demo_file};
  po.out = path;
  po.representation = cell.method;
  if (cell.method == "cat") po.tokenizer = codecs.cat;
  if (cell.method == "fast" || cell.method == "vq") po.codec = codecs.of(cell.method);
  po.preset = o.policy_preset;
  po.steps = o.policy_steps;
  po.batch = o.policy_batch;
  po.lr = o.policy_lr;
  po.lr_min = o.policy_lr / 10;
  po.seed = cell.train_seed;
  po.threads = one_thread ? 1 : o.threads;
  po.device = o.device;
  po.quiet = o.quiet || one_thread;
  po.checkpoint_every = std::max<int64_t>(1, std::min<int64_t>(500, o.policy_steps));
  return po;
}

/// Trains the cell's policy unless a finished checkpoint is there; returns its path.
std::string train_cell_policy(const FreqSweepOptions& o, const SweepDemos& demos,
                              const SweepCodecs& codecs, const std::string& stem, SweepCell& cell,
                              SweepLog& log, bool one_thread) {
  const std::string path = (fs::path(o.out) / "policies" / (stem + ".ckpt")).string();
  policy::PolicyTrainOptions po =
      policy_options(o, cell, demos.at({cell.task, cell.fs}), codecs, path, one_thread);
  std::string representation_file;
  if (cell.method == "cat") representation_file = " --tokenizer " + po.tokenizer;
  if (!po.codec.empty()) representation_file = " --codec " + po.codec;
  const std::string cmd = fmt::format(
      "trajcat train-policy --data {} --repr {}{} --preset {} --steps {} --batch {} --lr "
      "{:g} --lr-min {:g} --seed {} --out {}{}",
      po.data[0], cell.method, representation_file, o.policy_preset, o.policy_steps, o.policy_batch,
      po.lr, po.lr_min, po.seed, path, device_flag(o.device));
  if (still_to_train(path, o.policy_steps, cmd, log, po.resume)) {
    cell.train_wall_s = policy::train_policy(po).wall_s;
  }
  return path;
}

std::string eval_path(const FreqSweepOptions& o, const std::string& stem) {
  return (fs::path(o.out) / "eval" / (stem + ".json")).string();
}

/// The cell's evaluation under out/eval when it is there, readable and of o.episodes episodes.
std::optional<ClosedLoopReport> finished_evaluation(const FreqSweepOptions& o,
                                                    const std::string& stem) {
  const std::string path = eval_path(o, stem);
  if (!fs::exists(path)) return std::nullopt;
  try {
    ClosedLoopReport report = ClosedLoopReport::from_json(json::parse(read_file(path)));
    if (report.episodes == o.episodes) return report;
  } catch (const std::exception&) {
    // unreadable or of another size: measured again
  }
  return std::nullopt;
}

/// The cell's closed-loop report, measured and written.
ClosedLoopReport evaluate_cell(const FreqSweepOptions& o, const std::string& policy_path,
                               const std::string& stem, const SweepCell& cell, SweepLog& log,
                               bool one_thread) {
  const std::string path = eval_path(o, stem);
  const uint64_t seed = kEvalSeedOffset + o.seed;
  const std::string cmd = fmt::format(
      "trajcat eval --policy {} --task {} --fs {:g} --episodes {} --seed {} --json {}{}",
      policy_path, cell.task, cell.fs, o.episodes, seed, path, device_flag(o.device));
  log.record(cmd);
  log.note(cmd);
  policy::Policy pol = policy::Policy::load(policy_path, seed, o.device);
  ClosedLoopOptions eo;
  eo.task = cell.task;
  eo.fs = cell.fs;
  eo.episodes = o.episodes;
  eo.seed = seed;
  eo.quiet = o.quiet || one_thread;
  ClosedLoopReport report = evaluate_policy(pol, eo);
  json j = report.to_json();
  j["policy"] = policy_path;
  write_file_atomic(path, j.dump(2) + "\n");
  return report;
}

}  // namespace

bool still_to_train(const std::string& path, int64_t steps, const std::string& cmd, SweepLog& log,
                    bool& resume) {
  const int64_t step = checkpoint_step(path);
  if (step >= steps) {
    log.skip(cmd);
    return false;
  }
  resume = step >= 0;
  log.record(cmd + (resume ? " --resume" : ""));
  log.note(cmd);
  return true;
}

namespace {

/// The delta units the tokenizer checkpoint at `path` records, and whether it holds a
/// `rate_units` section (per-second units on data with delta dimensions); units "" when there
/// is no readable checkpoint. A run that records no units was made in "step".
std::pair<std::string, bool> recorded_delta_units(const std::string& path) {
  if (!fs::exists(path)) return {"", false};
  try {
    CheckpointReader reader = CheckpointReader::open(path);
    const json options = reader.json("training").value("options", json::object());
    return {options.value("delta_units", "step"), reader.has("rate_units")};
  } catch (const std::exception&) {
    return {"", false};  // unreadable: trained again (or refused) by train_cat
  }
}

/// Whether the first training file of `o` has delta action dimensions (where units matter).
bool has_delta_dims(const codec::CatTrainOptions& o) {
  data::LoadOptions lo;
  lo.fs = o.input_fs;
  lo.episodes = data::EpisodeSelection::parse(o.episodes);
  lo.load_observations = false;
  for (const auto& e : data::load_dataset(o.data.front(), lo).episodes) {
    for (data::ActionKind kind : e.action_kinds) {
      if (kind == data::ActionKind::kDelta) return true;
    }
  }
  return false;
}

}  // namespace

void train_tokenizer_unless_done(codec::CatTrainOptions co, const std::string& command,
                                 SweepLog& log) {
  const auto [units, per_second] = recorded_delta_units(co.out);
  if (!units.empty() && units != co.delta_units) {
    // Only a difference the data can show: without delta dimensions both units are the same.
    TRAJCAT_CHECK(!per_second && !(co.delta_units == "second" && has_delta_dims(co)),
                  "'{}' holds a tokenizer trained with --delta-units {}, not {}; pass "
                  "--cat-delta-units {}, use another --out, or remove it to start over",
                  co.out, units, co.delta_units, units);
  }
  if (still_to_train(co.out, co.steps, command + " --delta-units " + co.delta_units, log,
                     co.resume)) {
    codec::train_cat(co);
  }
}

codec::CatTrainOptions sweep_tokenizer_options(const FreqSweepOptions& o,
                                               const std::vector<std::string>& files,
                                               const std::string& path) {
  codec::CatTrainOptions co;
  co.data = files;
  co.out = path;
  co.preset = o.cat_preset;
  codec::use_default_rate_range(co);
  co.config_overrides = o.cat_overrides;
  co.delta_units = o.cat_delta_units;
  co.balance = o.cat_balance;
  co.steps = o.cat_steps;
  co.batch = o.cat_batch;
  co.lr = o.cat_lr;
  co.seed = o.seed;
  co.threads = o.threads;
  co.device = o.device;
  co.quiet = o.quiet;
  co.checkpoint_every = std::max<int64_t>(1, std::min<int64_t>(500, o.cat_steps));
  return co;
}

std::string set_flags(const nlohmann::json& overrides) {
  std::string s;
  for (const auto& [key, value] : overrides.items()) {
    s += fmt::format(" --set {}={}", key,
                     value.is_string() ? value.get<std::string>() : value.dump());
  }
  return s;
}

void FreqSweepOptions::validate() const {
  TRAJCAT_CHECK(!out.empty(), "freq-sweep: no output directory (--out)");
  TRAJCAT_CHECK(!tasks.empty(), "freq-sweep: no tasks (--tasks)");
  TRAJCAT_CHECK(!rates.empty(), "freq-sweep: no rates (--fs)");
  for (double fs : rates) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "freq-sweep: impossible rate {} Hz", fs);
  }
  TRAJCAT_CHECK(!methods.empty(), "freq-sweep: no methods");
  for (const auto& m : methods) {
    TRAJCAT_CHECK(m == "cat" || m == "raw" || m == "fast" || m == "vq",
                  "freq-sweep: method '{}' is not cat, raw, fast or vq", m);
  }
  TRAJCAT_CHECK(vq_steps >= 0, "--vq-steps {}: expected ≥ 0", vq_steps);
  TRAJCAT_CHECK(demos >= 1, "--demos {}: expected at least 1", demos);
  TRAJCAT_CHECK(episodes >= 1, "--episodes {}: expected at least 1", episodes);
  TRAJCAT_CHECK(train_seeds >= 1, "--train-seeds {}: expected at least 1", train_seeds);
  TRAJCAT_CHECK(bootstrap >= 100, "--bootstrap {}: expected at least 100 resamples", bootstrap);
  TRAJCAT_CHECK(cat_steps >= 1 && policy_steps >= 1, "freq-sweep: steps must be ≥ 1");
  TRAJCAT_CHECK(cat_batch >= 1 && policy_batch >= 1, "freq-sweep: batch sizes must be ≥ 1");
  TRAJCAT_CHECK(jobs >= 1, "--jobs {}: expected at least 1", jobs);
  TRAJCAT_CHECK(cat_delta_units == "step" || cat_delta_units == "second",
                "--cat-delta-units '{}': expected 'step' or 'second'", cat_delta_units);
  TRAJCAT_CHECK(cat_balance == "none" || cat_balance == "files",
                "--cat-balance '{}': expected 'none' or 'files'", cat_balance);
  TRAJCAT_CHECK(cat_balance == "none" || cat_tokenizer.empty(),
                "--cat-balance {} applies to the tokenizer the sweep trains, not to "
                "--cat-tokenizer '{}' (trained elsewhere: train-tokenizer --balance)",
                cat_balance, cat_tokenizer);
  TRAJCAT_CHECK(cat_tokenizer.empty() || fs::is_regular_file(cat_tokenizer),
                "--cat-tokenizer '{}': no such file", cat_tokenizer);
  nn::parse_device(device);  // names --device and why it cannot be used
}

std::string device_flag(const std::string& device) {
  return device == "cpu" ? "" : " --device " + device;
}

json FreqSweepOptions::to_json() const {
  return {{"tasks", tasks},
          {"rates", rates},
          {"methods", methods},
          {"demos", demos},
          {"episodes", episodes},
          {"train_seeds", train_seeds},
          {"bootstrap", bootstrap},
          {"out", out},
          {"seed", seed},
          {"cat_preset", cat_preset},
          {"cat_steps", cat_steps},
          {"cat_batch", cat_batch},
          {"cat_lr", cat_lr},
          {"cat_overrides", cat_overrides},
          {"cat_delta_units", cat_delta_units},
          {"cat_balance", cat_balance},
          {"cat_tokenizer", cat_tokenizer},
          {"vq_steps", vq_steps},
          {"policy_preset", policy_preset},
          {"policy_steps", policy_steps},
          {"policy_batch", policy_batch},
          {"policy_lr", policy_lr},
          {"threads", threads},
          {"jobs", jobs},
          {"device", device}};
}

SweepLog::SweepLog(const std::string& path, bool quiet) : out_(path, std::ios::app), quiet_(quiet) {
  TRAJCAT_CHECK(out_.good(), "cannot open the command log '{}'", path);
}

void SweepLog::write(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::gmtime(&now));
  out_ << "[" << stamp << "] " << line << "\n";
  out_.flush();
}

void SweepLog::run(const std::string& command) {
  write(command);
  note(command);
}

void SweepLog::skip(const std::string& command) { write("skip (done): " + command); }

void SweepLog::record(const std::string& line) { write(line); }

void SweepLog::note(const std::string& line) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  spdlog::info("{}", line);
}

void check_sweep_settings(const FreqSweepOptions& o) {
  const json all = o.to_json();
  json settings = json::object();
  for (const char* key :
       {"demos", "seed", "cat_preset", "cat_steps", "cat_batch", "cat_lr", "cat_overrides",
        "cat_delta_units", "cat_balance", "cat_tokenizer", "vq_steps", "policy_preset",
        "policy_steps", "policy_batch", "policy_lr"}) {
    settings[key] = all.at(key);
  }
  json defaults = FreqSweepOptions().to_json();
  defaults["cat_delta_units"] = "step";  // the default when sweeps did not record it
  defaults["cat_balance"] = "none";      // the only choice before it was recorded
  if (!o.cat_tokenizer.empty()) {
    // What the file computes, not only its path: another tokenizer written to the same path is
    // refused, the same one trained again (other bytes, same weights) is not. Directories made
    // before this was recorded are taken to hold this one. (The whole-file SHA-256 recorded on
    // 2026-12-25 and the CRC-32 before it are not checked: the first differs between identical
    // runs, the second is the same for every checkpoint.)
    settings["cat_tokenizer_model_sha256"] = codec::cat_tokenizer_digest(o.cat_tokenizer);
    defaults["cat_tokenizer_model_sha256"] = settings["cat_tokenizer_model_sha256"];
  }
  check_recorded_settings((fs::path(o.out) / "settings.json").string(), settings, defaults,
                          "freq-sweep", o.out, "a sweep");
}

void check_recorded_settings(const std::string& path, const json& settings, const json& defaults,
                             const std::string& command, const std::string& dir,
                             const std::string& holds, bool write) {
  if (!fs::exists(path)) {
    if (write) write_file_atomic(path, settings.dump(2) + "\n");
    return;
  }
  json recorded;
  try {
    recorded = json::parse(read_file(path));
  } catch (const std::exception& e) {
    fail("{}: '{}' cannot be read ({}); remove it to start over", command, path,
         describe_json_error(e));
  }
  for (const auto& [key, value] : settings.items()) {
    // A setting added after the directory was started reads as its default of that time.
    const bool known = recorded.is_object() && recorded.contains(key);
    const bool defaulted = !known && defaults.is_object() && defaults.contains(key);
    const json made = known ? recorded[key] : defaulted ? defaults.at(key) : json();
    TRAJCAT_CHECK(
        recorded.is_object() && (known || defaulted) && made == value,
        "{}: '{}' holds {} made with {} {}{}, not {}; use another --out, or remove it "
        "to start over",
        command, dir, holds, key, recorded.is_object() && (known || defaulted) ? made.dump() : "?",
        recorded.is_object() && defaulted ? " (not recorded: the default then)" : "", value.dump());
  }
}

SweepDemos collect_sweep_demos(const FreqSweepOptions& o, SweepLog& log) {
  SweepDemos demos;
  for (const auto& task : o.tasks) {
    for (double fs : o.rates) {
      const std::string path =
          (fs::path(o.out) / "demos" / fmt::format("{}-{}.hdf5", task, rate_name(fs))).string();
      demos[{task, fs}] = path;
      const std::string cmd =
          fmt::format("trajcat sim collect --task {} --fs {:g} --episodes {} --seed {} --out {}",
                      task, fs, o.demos, o.seed, path);
      if (complete_demos(path, o.demos)) {
        log.skip(cmd);
        continue;
      }
      log.run(cmd);
      sim::CollectOptions co;
      co.task = task;
      co.fs = fs;
      co.episodes = o.demos;
      co.seed = o.seed;
      co.source = path;
      co.quiet = o.quiet;
      data::save_dataset(sim::collect_demonstrations(co).dataset, path);
    }
  }
  return demos;
}

std::string train_sweep_tokenizer(const FreqSweepOptions& o, const SweepDemos& demos,
                                  SweepLog& log) {
  if (std::find(o.methods.begin(), o.methods.end(), "cat") == o.methods.end()) return "";
  if (!o.cat_tokenizer.empty()) {
    codec::CatTokenizer::load(o.cat_tokenizer);  // verified (checksums, config) before any cell
    log.record(fmt::format(
        "tokenizer: {} (--cat-tokenizer, model sha256 {}, file sha256 {}), not trained here",
        o.cat_tokenizer, codec::cat_tokenizer_digest(o.cat_tokenizer),
        file_sha256(o.cat_tokenizer)));
    return o.cat_tokenizer;
  }
  // Files in table order (task, then rate), the order the tokenizer's data list records.
  std::vector<std::string> files;
  for (const auto& task : o.tasks) {
    for (double fs : o.rates) files.push_back(demos.at({task, fs}));
  }
  const std::string path = (fs::path(o.out) / "cat.ckpt").string();
  codec::CatTrainOptions co = sweep_tokenizer_options(o, files, path);
  const std::string cmd = fmt::format(
      "trajcat train-tokenizer --data {} --out {} --preset {}{} --steps {} --batch {} --lr {:g} "
      "--seed {}{}{}",
      fmt::join(files, " "), path, o.cat_preset, set_flags(o.cat_overrides), o.cat_steps,
      o.cat_batch, co.lr, o.seed, o.cat_balance == "none" ? "" : " --balance " + o.cat_balance,
      device_flag(o.device));
  train_tokenizer_unless_done(co, cmd, log);
  return path;
}

const std::string& SweepCodecs::of(const std::string& method) const {
  static const std::string none;
  if (method == "cat") return cat;
  if (method == "fast") return fast;
  if (method == "vq") return vq;
  return none;
}

SweepCodecs fit_sweep_codecs(const FreqSweepOptions& o, const SweepDemos& demos, SweepCodecs codecs,
                             SweepLog& log) {
  std::vector<std::string> files;  // table order, as the tokenizer's
  for (const auto& task : o.tasks) {
    for (double fs : o.rates) files.push_back(demos.at({task, fs}));
  }
  for (const char* name : {"fast", "vq"}) {
    if (std::find(o.methods.begin(), o.methods.end(), name) == o.methods.end()) continue;
    const std::string path = (fs::path(o.out) / (std::string(name) + ".codec")).string();
    (name == std::string("fast") ? codecs.fast : codecs.vq) = path;
    codec::FitOptions fit;
    fit.seed = o.seed;
    fit.threads = o.threads;
    fit.quiet = o.quiet;
    if (name == std::string("vq")) fit.steps = o.vq_steps;
    const std::string cmd = fmt::format(
        "trajcat fit-codec --codec {} --data {}{} --seed {} --out {}", name, fmt::join(files, " "),
        fit.steps > 0 ? fmt::format(" --steps {}", fit.steps) : "", o.seed, path);
    if (fs::exists(path)) {
      try {
        codec::load_codec(path);
        log.skip(cmd);
        continue;
      } catch (const Error&) {
        // unreadable: fitted again below
      }
    }
    log.run(cmd);
    codec::fit_codec_on_files(name, nlohmann::json::object(), files, fit, 1.0, path);
  }
  return codecs;
}

std::vector<SweepCell> sweep_cells(const FreqSweepOptions& o) {
  std::vector<SweepCell> cells;
  for (const auto& task : o.tasks) {
    for (double fs : o.rates) {
      for (const auto& method : o.methods) {
        for (int k = 0; k < o.train_seeds; ++k) {
          SweepCell cell;
          cell.task = task;
          cell.fs = fs;
          cell.method = method;
          cell.train_seed = o.seed + static_cast<uint64_t>(k);
          cells.push_back(cell);
        }
      }
    }
  }
  return cells;
}

std::string sweep_cell_stem(const SweepCell& cell) {
  return fmt::format("{}-{}-{}-seed{}", cell.task, rate_name(cell.fs), cell.method,
                     cell.train_seed);
}

void record_cell_report(SweepCell& cell, const ClosedLoopReport& report) {
  cell.evaluated = true;
  cell.successes = report.successes;
  cell.episodes = report.episodes;
  cell.success_rate = report.success_rate;
  cell.ci_low = report.interval.low;
  cell.ci_high = report.interval.high;
  cell.mean_time_to_success_s = report.mean_time_to_success_s;
  cell.failures = report.failures;
  cell.episode_success.clear();
  for (const auto& e : report.outcomes) cell.episode_success.push_back(e.success ? 1 : 0);
}

void run_sweep_cell(const FreqSweepOptions& o, const SweepDemos& demos, const SweepCodecs& codecs,
                    SweepCell& cell, SweepLog& log, bool one_thread) {
  const std::string stem = sweep_cell_stem(cell);
  if (auto done = finished_evaluation(o, stem)) {
    // The evaluation is all the report needs: the policy is not trained again, so a sweep
    // directory restored from its committed settings.json and eval/ needs none.
    log.skip(fmt::format("{} (evaluated: {})", stem, eval_path(o, stem)));
    record_cell_report(cell, *done);
    return;
  }
  const std::string policy_path = train_cell_policy(o, demos, codecs, stem, cell, log, one_thread);
  const ClosedLoopReport report = evaluate_cell(o, policy_path, stem, cell, log, one_thread);
  record_cell_report(cell, report);
  log.note(fmt::format("{} {:g} Hz {} seed {}: {}/{} = {:.1f}%", cell.task, cell.fs, cell.method,
                       cell.train_seed, report.successes, report.episodes,
                       100 * report.success_rate));
}

void run_sweep_cells(const FreqSweepOptions& o, const SweepDemos& demos, const SweepCodecs& codecs,
                     std::vector<SweepCell>& cells, SweepLog& log) {
  if (o.jobs <= 1) {
    for (auto& cell : cells) run_sweep_cell(o, demos, codecs, cell, log);
    return;
  }
  at::set_num_threads(1);
  std::atomic<size_t> next{0};
  std::mutex errors_mutex;
  std::vector<std::string> errors;
  std::vector<std::thread> workers;
  for (int j = 0; j < o.jobs; ++j) {
    workers.emplace_back([&] {
      for (size_t i = next++; i < cells.size(); i = next++) {
        try {
          run_sweep_cell(o, demos, codecs, cells[i], log, /*one_thread=*/true);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(errors_mutex);
          errors.push_back(fmt::format("{} {:g} Hz {} seed {}: {}", cells[i].task, cells[i].fs,
                                       cells[i].method, cells[i].train_seed, e.what()));
        }
      }
    });
  }
  for (auto& w : workers) w.join();
  TRAJCAT_CHECK(errors.empty(), "freq-sweep: {} cell(s) failed: {}", errors.size(),
                fmt::join(errors, "; "));
}

std::vector<std::string> open_methods(const FreqSweepOptions& o) {
  const std::vector<SweepCell> cells = sweep_cells(o);
  std::vector<std::string> open;
  for (const std::string& m : o.methods) {
    const bool pending = std::any_of(cells.begin(), cells.end(), [&](const SweepCell& c) {
      return c.method == m && !finished_evaluation(o, sweep_cell_stem(c)).has_value();
    });
    if (pending) open.push_back(m);
  }
  return open;
}

/// Policy training times the out directory's previous report (sweep.json) recorded, by cell stem;
/// empty when there is none or it cannot be read.
std::map<std::string, double> recorded_train_times(const FreqSweepOptions& o) {
  std::map<std::string, double> times;
  const fs::path path = fs::path(o.out) / "sweep.json";
  if (!fs::exists(path)) return times;
  try {
    const json report = json::parse(read_file(path.string()));
    for (const json& entry : report.at("cells")) {
      SweepCell c;
      c.task = entry.at("task").get<std::string>();
      c.fs = entry.at("fs").get<double>();
      c.method = entry.at("method").get<std::string>();
      c.train_seed = entry.at("train_seed").get<uint64_t>();
      times[sweep_cell_stem(c)] = entry.value("train_wall_s", 0.0);
    }
  } catch (const std::exception&) {
    return {};  // an unreadable report only loses the old timings
  }
  return times;
}

/// A cell not trained by this run (its policy or evaluation was on disk) keeps the training
/// time the previous report recorded, so resuming or restoring a sweep does not zero it.
void keep_recorded_train_times(const std::map<std::string, double>& recorded,
                               std::vector<SweepCell>& cells) {
  for (SweepCell& c : cells) {
    auto it = recorded.find(sweep_cell_stem(c));
    if (c.train_wall_s == 0 && it != recorded.end()) c.train_wall_s = it->second;
  }
}

FreqSweepResult run_freq_sweep(const FreqSweepOptions& o) {
  o.validate();
  for (const char* sub : {"demos", "policies", "eval"}) {
    fs::create_directories(fs::path(o.out) / sub);
  }
  SweepLog log((fs::path(o.out) / "commands.log").string(), o.quiet);
  log.record(fmt::format("# freq-sweep {}", o.to_json().dump()));
  check_sweep_settings(o);
  std::vector<SweepCell> cells = sweep_cells(o);
  SweepDemos demos;
  SweepCodecs codecs;
  // Only the methods with a cell still to evaluate need their tokenizer or codec.
  FreqSweepOptions open = o;
  open.methods = open_methods(o);
  if (open.methods.empty()) {
    log.record("every cell's evaluation is on disk: no demonstrations, tokenizer or policy needed");
  } else {
    demos = collect_sweep_demos(o, log);
    codecs.cat = train_sweep_tokenizer(open, demos, log);
    codecs = fit_sweep_codecs(open, demos, codecs, log);
  }
  const std::map<std::string, double> recorded = recorded_train_times(o);
  run_sweep_cells(o, demos, codecs, cells, log);
  keep_recorded_train_times(recorded, cells);
  FreqSweepResult result = write_sweep_report(o, cells);
  log.record(fmt::format("report: {} {} {}", result.table_path, result.csv_path, result.plot_path));
  return result;
}

}  // namespace trajcat::eval
