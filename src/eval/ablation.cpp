#include "trajcat/eval/ablation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/codec/recon_eval.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/resample.h"
#include "trajcat/eval/freq_sweep.h"
#include "trajcat/nn/device.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

AblationVariant variant(const std::string& study, const std::string& name, const std::string& label,
                        json overrides) {
  return {study, name, label, std::move(overrides), false};
}

FreqSweepOptions sweep_options(const AblationOptions& o, const AblationVariant& v) {
  FreqSweepOptions so;
  so.tasks = o.tasks;
  so.rates = o.rates;
  so.methods = {"cat"};
  so.demos = o.demos;
  so.episodes = o.episodes;
  so.train_seeds = o.train_seeds;
  so.out = (fs::path(o.out) / "sweeps" / v.name).string();
  so.seed = o.seed;
  so.cat_preset = o.cat_preset;
  so.cat_steps = o.cat_steps;
  so.cat_batch = o.cat_batch;
  so.cat_overrides = v.overrides;
  so.cat_delta_units = o.cat_delta_units;
  so.policy_preset = o.policy_preset;
  so.policy_steps = o.policy_steps;
  so.policy_batch = o.policy_batch;
  so.threads = o.threads;
  so.jobs = o.jobs;
  so.device = o.device;
  so.quiet = o.quiet;
  return so;
}

/// The reconstruction tokenizer of `v`, trained on the training episodes of recon_data.
std::string train_recon_tokenizer(const AblationOptions& o, const AblationVariant& v,
                                  const std::string& dir, SweepLog& log) {
  codec::CatTrainOptions co = sweep_tokenizer_options(sweep_options(o, v), o.recon_data,
                                                      (fs::path(dir) / "cat.ckpt").string());
  co.episodes = o.recon_train_episodes;
  co.input_fs = o.recon_input_fs;
  const std::string cmd = fmt::format(
      "trajcat train-tokenizer --data {} --episodes {} --preset {}{} --steps {} --batch {} "
      "--seed {} --out {}{}",
      fmt::join(o.recon_data, " "), o.recon_train_episodes, o.cat_preset, set_flags(v.overrides),
      o.cat_steps, o.cat_batch, o.seed, co.out, device_flag(o.device));
  train_tokenizer_unless_done(co, cmd, log);
  return co.out;
}

/// The (rate, NMSE) pairs of a recon.json holding exactly the recon rates; empty when the file
/// is missing, unreadable or of other rates.
std::vector<std::pair<double, double>> finished_recon(const AblationOptions& o,
                                                      const std::string& path) {
  std::vector<std::pair<double, double>> out;
  if (!fs::exists(path)) return out;
  try {
    const json report = json::parse(read_file(path));  // kept: .at() refers into it
    for (const auto& r : report.at("results")) {
      out.emplace_back(r.at("fs").get<double>(), r.at("nmse").get<double>());
    }
  } catch (const std::exception&) {
    out.clear();  // unreadable: measured again
  }
  bool same_rates = out.size() == o.recon_rates.size();
  for (size_t i = 0; same_rates && i < out.size(); ++i) {
    same_rates = std::abs(out[i].first - o.recon_rates[i]) < 1e-9;
  }
  if (!same_rates) out.clear();
  return out;
}

/// out/recon/settings.json: what every reconstruction under out/recon was made with (data,
/// episodes, tokenizer budget, units, seed). The first run writes it (unless `write` is false);
/// a later run must have the same, or it would reuse figures made otherwise under its own labels:
/// throws trajcat::Error naming the first setting that differs.
void check_recon_settings(const AblationOptions& o, bool write) {
  const json settings = {{"recon_data", o.recon_data},
                         {"recon_train_episodes", o.recon_train_episodes},
                         {"recon_test_episodes", o.recon_test_episodes},
                         {"recon_input_fs", o.recon_input_fs},
                         {"seed", o.seed},
                         {"cat_preset", o.cat_preset},
                         {"cat_steps", o.cat_steps},
                         {"cat_batch", o.cat_batch},
                         {"cat_delta_units", o.cat_delta_units}};
  const fs::path dir = fs::path(o.out) / "recon";
  if (write) fs::create_directories(dir);
  check_recorded_settings((dir / "settings.json").string(), settings, json(), "experiment ablate",
                          dir.string(), "reconstructions", write);
}

std::string recon_dir(const AblationOptions& o, const AblationVariant& v) {
  return (fs::path(o.out) / "recon" / v.name).string();
}

/// Held-out NMSE against the recorded actions at every recon rate (recon.json, reused when
/// it holds every rate).
std::vector<std::pair<double, double>> reconstruction_stage(const AblationOptions& o,
                                                            const AblationVariant& v,
                                                            SweepLog& log) {
  const std::string dir = recon_dir(o, v);
  fs::create_directories(dir);
  const std::string path = (fs::path(dir) / "recon.json").string();
  const std::string cmd =
      fmt::format("trajcat eval-recon --ckpt {} --data {} --episodes {} --fs {} --json {}",
                  (fs::path(dir) / "cat.ckpt").string(), fmt::join(o.recon_data, " "),
                  o.recon_test_episodes, fmt::join(o.recon_rates, ","), path);
  // Figures on disk are enough (check_recon_settings vouches for them): a directory restored
  // from committed recon.json files trains no tokenizer.
  std::vector<std::pair<double, double>> out = finished_recon(o, path);
  if (!out.empty()) {
    log.skip(cmd);
    return out;
  }
  const std::string ckpt = train_recon_tokenizer(o, v, dir, log);
  log.run(cmd);
  codec::CatTokenizer cat = codec::CatTokenizer::load(ckpt);
  data::Dataset test;
  for (const auto& file : o.recon_data) {
    data::LoadOptions lo;
    lo.load_observations = false;
    lo.episodes = data::EpisodeSelection::parse(o.recon_test_episodes);
    lo.fs = o.recon_input_fs;
    for (auto& e : data::load_dataset(file, lo).episodes) test.episodes.push_back(std::move(e));
  }
  data::ChunkSpec spec;
  json results = json::array();
  for (double fs : o.recon_rates) {
    const codec::ReconMetrics m = codec::evaluate_reconstruction(
        cat.model(), cat.normalizer(), data::resample(test, fs), spec, /*stride=*/1,
        /*batch_size=*/256, cat.rate_units());
    out.emplace_back(fs, m.nmse);
    results.push_back(m.to_json());
  }
  write_file_atomic(path,
                    json{{"tokenizer", ckpt}, {"variant", v.name}, {"results", results}}.dump(2));
  return out;
}

/// Hard links to the shared demonstrations in a variant's sweep directory (so every sweep
/// trains on the same files without collecting them again).
void link_demos(const SweepDemos& shared, const std::string& sweep_dir) {
  fs::create_directories(fs::path(sweep_dir) / "demos");
  for (const auto& [key, file] : shared) {
    const fs::path target = fs::path(sweep_dir) / "demos" / fs::path(file).filename();
    if (fs::exists(target)) continue;
    std::error_code ec;
    fs::create_hard_link(file, target, ec);
    if (ec) fs::copy_file(file, target);
  }
}

/// The demonstrations every variant's sweep trains on, under out/demos.
SweepDemos collect_shared_demos(const AblationOptions& o, SweepLog& log) {
  FreqSweepOptions demos = sweep_options(o, ablation_variants({}).front());
  demos.out = o.out;
  fs::create_directories(fs::path(o.out) / "demos");
  return collect_sweep_demos(demos, log);
}

std::string sweep_command(const AblationOptions& o, const AblationVariant& v,
                          const FreqSweepOptions& so) {
  return fmt::format(
      "trajcat experiment freq-sweep --tasks {} --fs {} --methods cat --out {}"
      " (variant {}; its own commands.log has every stage)",
      fmt::join(o.tasks, ","), fmt::join(o.rates, ","), so.out, v.name);
}

/// Every stage of `v` run (or skipped where finished).
AblationRow measured_row(const AblationOptions& o, const AblationVariant& v, SweepDemos& shared,
                         SweepLog& log) {
  AblationRow row;
  row.variant = v;
  if (!o.recon_data.empty()) row.recon = reconstruction_stage(o, v, log);
  if (!o.tasks.empty()) {
    const FreqSweepOptions so = sweep_options(o, v);
    if (!open_methods(so).empty()) {
      if (shared.empty()) shared = collect_shared_demos(o, log);
      link_demos(shared, so.out);
    }
    log.run(sweep_command(o, v, so));
    row.success = run_freq_sweep(so).statistics.cells;
  }
  return row;
}

/// The finished stages of `v` only (report_only): nothing trained, collected or evaluated.
AblationRow finished_row(const AblationOptions& o, const AblationVariant& v, SweepLog& log) {
  AblationRow row;
  row.variant = v;
  if (!o.recon_data.empty()) {
    row.recon = finished_recon(o, (fs::path(recon_dir(o, v)) / "recon.json").string());
    if (row.recon.empty()) {
      row.finished = false;
      log.note(fmt::format("variant {}: reconstruction not finished", v.name));
    }
  }
  if (!o.tasks.empty()) {
    const FreqSweepOptions so = sweep_options(o, v);
    if (open_methods(so).empty()) {
      log.skip(sweep_command(o, v, so));
      row.success = run_freq_sweep(so).statistics.cells;
    } else {
      row.finished = false;
      log.note(fmt::format("variant {}: closed loop not finished (cells missing in {}/eval)",
                           v.name, so.out));
    }
  }
  return row;
}

}  // namespace

std::vector<AblationVariant> ablation_variants(const std::vector<std::string>& studies) {
  AblationVariant reference =
      variant("reference", "reference", "F-RoPE, K = 4, λ = 0.1, causal", json::object());
  reference.reference = true;
  std::vector<AblationVariant> out = {reference};
  for (const auto& study : studies) {
    if (study == "pos") {
      out.push_back(
          variant("pos", "pos-learned", "learned positions", {{"pos_encoding", "learned"}}));
      out.push_back(variant("pos", "pos-none", "no positions", {{"pos_encoding", "none"}}));
    } else if (study == "k") {
      for (int k : {1, 2, 8}) {
        out.push_back(
            variant("k", fmt::format("k{}", k), fmt::format("K = {}", k), {{"num_latents", k}}));
      }
    } else if (study == "lambda") {
      for (double l : {0.0, 0.01, 1.0}) {
        out.push_back(variant("lambda", fmt::format("lambda{:g}", l), fmt::format("λ = {:g}", l),
                              {{"lambda", l}}));
      }
    } else if (study == "mask") {
      out.push_back(
          variant("mask", "mask-full", "full decoder attention", {{"decoder_mask", "full"}}));
    } else {
      fail("experiment ablate: unknown study '{}' (valid: pos, k, lambda, mask)", study);
    }
  }
  return out;
}

void AblationOptions::validate() const {
  TRAJCAT_CHECK(!out.empty(), "experiment ablate: no output directory (--out)");
  TRAJCAT_CHECK(!studies.empty(), "experiment ablate: no studies (--studies)");
  ablation_variants(studies);  // names the unknown study
  TRAJCAT_CHECK(!recon_data.empty() || !tasks.empty(),
                "experiment ablate: nothing to measure (no --recon-data and no --tasks)");
  for (double fs : recon_rates) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "--recon-fs: impossible rate {} Hz", fs);
  }
  TRAJCAT_CHECK(recon_data.empty() || !recon_rates.empty(), "--recon-fs: no rates");
  if (!tasks.empty()) sweep_options(*this, ablation_variants({}).front()).validate();
  TRAJCAT_CHECK(cat_steps >= 1 && cat_batch >= 1, "experiment ablate: tokenizer budget < 1");
  TRAJCAT_CHECK(cat_delta_units == "step" || cat_delta_units == "second",
                "--cat-delta-units '{}': expected 'step' or 'second'", cat_delta_units);
  nn::parse_device(device);  // names --device and why it cannot be used
}

json AblationOptions::to_json() const {
  return {{"studies", studies},
          {"out", out},
          {"seed", seed},
          {"recon_data", recon_data},
          {"recon_train_episodes", recon_train_episodes},
          {"recon_test_episodes", recon_test_episodes},
          {"recon_rates", recon_rates},
          {"tasks", tasks},
          {"rates", rates},
          {"demos", demos},
          {"episodes", episodes},
          {"train_seeds", train_seeds},
          {"cat_preset", cat_preset},
          {"cat_steps", cat_steps},
          {"cat_batch", cat_batch},
          {"cat_delta_units", cat_delta_units},
          {"policy_preset", policy_preset},
          {"policy_steps", policy_steps},
          {"policy_batch", policy_batch},
          {"jobs", jobs},
          {"device", device}};
}

AblationResult run_ablation(const AblationOptions& o) {
  o.validate();
  fs::create_directories(o.out);
  SweepLog log((fs::path(o.out) / "commands.log").string(), o.quiet);
  log.record(fmt::format("# experiment ablate {}", o.to_json().dump()));
  if (!o.recon_data.empty()) check_recon_settings(o, /*write=*/!o.report_only);
  SweepDemos shared;  // collected when the first variant with a cell to run needs them
  std::vector<AblationRow> rows;
  for (const AblationVariant& v : ablation_variants(o.studies)) {
    rows.push_back(o.report_only ? finished_row(o, v, log) : measured_row(o, v, shared, log));
  }
  AblationResult result = write_ablation_report(o, rows);
  log.record(fmt::format("report: {} {} {}", result.table_path, result.csv_path, result.plot_path));
  return result;
}

}  // namespace trajcat::eval
