// The frequency experiment end to end at a tiny budget: one task, two rates, both methods;
// every output is produced, and a rerun skips every finished stage.

#include "trajcat/eval/freq_sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <torch/cuda.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/codec/cat_tokenizer_digest.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/file_digest.h"
#include "trajcat/eval/closed_loop.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;

/// Lift at the rates given, 3 demonstrations, tiny tokenizer and policies (20 steps × 8), one
/// thread, quiet, into `out`.
FreqSweepOptions tiny_lift_sweep(std::vector<double> rates, const std::string& out) {
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.rates = std::move(rates);
  o.demos = 3;
  o.episodes = 2;
  o.out = out;
  o.cat_preset = "tiny";
  o.cat_steps = 20;
  o.cat_batch = 8;
  o.policy_preset = "tiny";
  o.policy_steps = 20;
  o.policy_batch = 8;
  o.threads = 1;
  o.quiet = true;
  return o;
}

TEST(FreqSweep, TinyEndToEndAndResume) {
  testing::ScratchDir dir;
  FreqSweepOptions o = tiny_lift_sweep({10, 25}, dir.file("sweep"));
  o.train_seeds = 2;
  FreqSweepResult r = run_freq_sweep(o);
  ASSERT_EQ(r.cells.size(), 8u);
  // Two seeds per (task, rate, method): two policies trained differently, one summary row.
  EXPECT_NE(read_file((fs::path(o.out) / "policies/lift-10hz-raw-seed0.ckpt").string()),
            read_file((fs::path(o.out) / "policies/lift-10hz-raw-seed1.ckpt").string()));
  ASSERT_EQ(r.statistics.cells.size(), 4u);
  EXPECT_EQ(r.statistics.cells[0].seeds, 2);
  EXPECT_EQ(r.statistics.cells[0].episodes, 4);
  for (const char* f :
       {"table.md", "results.csv", "success.png", "sweep.json", "commands.log", "cat.ckpt",
        "demos/lift-10hz.hdf5", "demos/lift-25hz.hdf5", "policies/lift-25hz-cat-seed0.ckpt",
        "policies/lift-10hz-raw-seed0.ckpt", "eval/lift-25hz-raw-seed0.json", "summary.csv"}) {
    EXPECT_TRUE(fs::exists(fs::path(o.out) / f)) << f;
  }
  const std::string table = read_file(r.table_path);
  EXPECT_NE(table.find("tokenizer: preset tiny"), std::string::npos) << table;
  EXPECT_NE(table.find("| lift |"), std::string::npos);
  EXPECT_NE(table.find("Avg.(Frequency)"), std::string::npos);
  EXPECT_NE(table.find("25 Hz cat"), std::string::npos);
  EXPECT_NE(table.find("| H1 | lift |"), std::string::npos) << table;
  EXPECT_NE(table.find("| H2 | lift |"), std::string::npos) << table;
  EXPECT_NE(table.find("bootstrap interval"), std::string::npos) << table;
  const auto report = ClosedLoopReport::from_json(nlohmann::json::parse(
      read_file((fs::path(o.out) / "eval/lift-10hz-cat-seed0.json").string())));
  EXPECT_EQ(report.episodes, 2);
  EXPECT_EQ(static_cast<int64_t>(report.outcomes.size()), 2);

  // Two jobs give the same policies and results as one.
  FreqSweepOptions p = o;
  p.out = dir.file("sweep-jobs");
  p.jobs = 2;
  FreqSweepResult rp = run_freq_sweep(p);
  EXPECT_EQ(read_file(rp.table_path), read_file(r.table_path));
  EXPECT_EQ(read_file(rp.csv_path), read_file(r.csv_path));

  // Rerun: every stage is skipped, the report is the same.
  const auto before = fs::last_write_time(fs::path(o.out) / "policies/lift-10hz-raw-seed0.ckpt");
  FreqSweepResult again = run_freq_sweep(o);
  EXPECT_EQ(fs::last_write_time(fs::path(o.out) / "policies/lift-10hz-raw-seed0.ckpt"), before);
  EXPECT_EQ(read_file(again.table_path), table);
  ASSERT_EQ(again.cells.size(), r.cells.size());
  for (size_t i = 0; i < r.cells.size(); ++i) {
    EXPECT_GT(r.cells[i].train_wall_s, 0.0);
    EXPECT_DOUBLE_EQ(again.cells[i].train_wall_s, r.cells[i].train_wall_s)
        << "a rerun keeps the training times the report recorded";
  }
  const std::string log = read_file(r.log_path);
  EXPECT_NE(log.find("skip (done): lift-10hz-raw-seed0 (evaluated: "), std::string::npos) << log;
  EXPECT_NE(log.find("every cell's evaluation is on disk"), std::string::npos) << log;
  EXPECT_NE(log.find("trajcat eval --policy"), std::string::npos);

  // Restored from what docs/results commits (settings.json and eval/): the same report, with
  // no demonstration, tokenizer or policy made.
  const fs::path restored = dir.file("restored");
  fs::create_directories(restored);
  fs::copy(fs::path(o.out) / "settings.json", restored / "settings.json");
  fs::copy(fs::path(o.out) / "eval", restored / "eval", fs::copy_options::recursive);
  fs::copy(fs::path(o.out) / "sweep.json", restored / "sweep.json");
  FreqSweepOptions from_eval = o;
  from_eval.out = restored.string();
  const FreqSweepResult restored_result = run_freq_sweep(from_eval);
  EXPECT_EQ(read_file(restored_result.table_path), table);
  EXPECT_DOUBLE_EQ(restored_result.cells[0].train_wall_s, r.cells[0].train_wall_s);
  EXPECT_FALSE(fs::exists(restored / "cat.ckpt"));
  EXPECT_TRUE(fs::is_empty(restored / "demos"));
  EXPECT_TRUE(fs::is_empty(restored / "policies"));
  // One evaluation missing: only its cell is trained again, with the demonstrations it needs
  // and no tokenizer (a raw cell).
  fs::remove(restored / "eval/lift-25hz-raw-seed1.json");
  EXPECT_EQ(read_file(run_freq_sweep(from_eval).table_path), table);
  EXPECT_TRUE(fs::exists(restored / "policies/lift-25hz-raw-seed1.ckpt"));
  EXPECT_FALSE(fs::exists(restored / "policies/lift-10hz-raw-seed0.ckpt"));
  EXPECT_FALSE(fs::exists(restored / "cat.ckpt"));
  // A cat cell missing: the tokenizer is trained again (the same one: same data and seed).
  fs::remove(restored / "eval/lift-10hz-cat-seed0.json");
  EXPECT_EQ(read_file(run_freq_sweep(from_eval).table_path), table);
  EXPECT_TRUE(fs::exists(restored / "cat.ckpt"));
  EXPECT_TRUE(fs::exists(restored / "policies/lift-10hz-cat-seed0.ckpt"));

  // Another budget into the same out/ would reuse these cells under its labels: refused.
  FreqSweepOptions longer = o;
  longer.policy_steps = 40;
  const std::string e = testing::error_of([&] { run_freq_sweep(longer); });
  EXPECT_NE(e.find("holds a sweep made with policy_steps 20, not 40"), std::string::npos) << e;
  EXPECT_EQ(fs::last_write_time(fs::path(o.out) / "policies/lift-10hz-raw-seed0.ckpt"), before);
  // So would a tokenizer in other delta units.
  FreqSweepOptions units = o;
  units.cat_delta_units = "step";
  const std::string eu = testing::error_of([&] { run_freq_sweep(units); });
  EXPECT_NE(eu.find("cat_delta_units \"second\", not \"step\""), std::string::npos) << eu;
  // The finished tokenizer itself (per-second units on the arm's delta dims) is not reused in
  // step units either, and the log says which units each tokenizer command used.
  EXPECT_NE(log.find("--delta-units second"), std::string::npos) << log;
  const codec::CatTrainOptions step_tokenizer =
      sweep_tokenizer_options(units, {(fs::path(o.out) / "demos/lift-10hz.hdf5").string()},
                              (fs::path(o.out) / "cat.ckpt").string());
  SweepLog quiet(dir.file("units.log"), true);
  const std::string et = testing::error_of(
      [&] { train_tokenizer_unless_done(step_tokenizer, "trajcat train-tokenizer", quiet); });
  EXPECT_NE(et.find("cat.ckpt' holds a tokenizer trained with --delta-units second, not step"),
            std::string::npos)
      << et;
}

/// --cat-tokenizer: the cat cells use a tokenizer trained elsewhere (the protocol's one
/// tokenizer across sweeps run task by task); none is trained, and the cells equal those of a
/// sweep that trained that same tokenizer itself.
TEST(FreqSweep, TokenizerFromAnotherSweep) {
  testing::ScratchDir dir;
  FreqSweepOptions o = tiny_lift_sweep({10}, dir.file("trained-here"));
  o.methods = {"cat"};
  o.episodes = 3;
  const FreqSweepResult own = run_freq_sweep(o);

  FreqSweepOptions shared = o;
  shared.out = dir.file("shared");
  shared.cat_tokenizer = (fs::path(o.out) / "cat.ckpt").string();
  const FreqSweepResult r = run_freq_sweep(shared);
  EXPECT_FALSE(fs::exists(fs::path(shared.out) / "cat.ckpt"));
  ASSERT_EQ(r.cells.size(), 1u);
  EXPECT_EQ(r.cells[0].episode_success, own.cells[0].episode_success);
  EXPECT_EQ(r.cells[0].successes, own.cells[0].successes);
  const std::string table = read_file(r.table_path);
  EXPECT_NE(table.find("tokenizer: the file " + shared.cat_tokenizer + " (--cat-tokenizer)"),
            std::string::npos)
      << table;
  const std::string log = read_file(r.log_path);
  const std::string recorded = codec::cat_tokenizer_digest(shared.cat_tokenizer);
  EXPECT_NE(log.find("(--cat-tokenizer, model sha256 " + recorded + ", file sha256 " +
                     file_sha256(shared.cat_tokenizer) + "), not trained here"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("trajcat train-tokenizer"), std::string::npos) << log;

  // The directory keeps its tokenizer: resuming it with one trained here is refused.
  FreqSweepOptions own_tokenizer = shared;
  own_tokenizer.cat_tokenizer.clear();
  const std::string e = testing::error_of([&] { run_freq_sweep(own_tokenizer); });
  EXPECT_NE(e.find("cat_tokenizer"), std::string::npos) << e;
  // So is another tokenizer written over the same path (checked before it is loaded)...
  EXPECT_NE(read_file((fs::path(shared.out) / "settings.json").string()).find(recorded),
            std::string::npos);
  const std::string own_bytes = read_file(shared.cat_tokenizer);
  const std::vector<std::string> demos = {(fs::path(o.out) / "demos" / "lift-10hz.hdf5").string()};
  codec::CatTrainOptions other = sweep_tokenizer_options(o, demos, dir.file("other.ckpt"));
  other.seed = o.seed + 1;
  codec::train_cat(other);
  fs::copy_file(other.out, shared.cat_tokenizer, fs::copy_options::overwrite_existing);
  const std::string changed = testing::error_of([&] { run_freq_sweep(shared); });
  EXPECT_NE(changed.find("cat_tokenizer_model_sha256 \"" + recorded + "\""), std::string::npos)
      << changed;
  // ...but the same tokenizer trained again is not, though its file's bytes may differ (the
  // optimizer state's order follows memory addresses).
  codec::CatTrainOptions again = sweep_tokenizer_options(o, demos, dir.file("again.ckpt"));
  codec::train_cat(again);
  EXPECT_EQ(codec::cat_tokenizer_digest(again.out), recorded);
  fs::copy_file(again.out, shared.cat_tokenizer, fs::copy_options::overwrite_existing);
  EXPECT_NO_THROW(run_freq_sweep(shared));
  write_file_atomic(shared.cat_tokenizer, own_bytes);
  // A missing file is named before anything runs, a corrupt one before any policy trains.
  FreqSweepOptions missing = shared;
  missing.out = dir.file("missing");
  missing.cat_tokenizer = dir.file("nope.ckpt");
  EXPECT_NE(testing::error_of([&] { run_freq_sweep(missing); }).find("--cat-tokenizer"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(missing.out));
  FreqSweepOptions corrupt = shared;
  corrupt.out = dir.file("corrupt");
  corrupt.cat_tokenizer = dir.file("corrupt.ckpt");
  write_file_atomic(corrupt.cat_tokenizer, "not a checkpoint");
  EXPECT_NE(testing::error_of([&] { run_freq_sweep(corrupt); }).find("corrupt.ckpt"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(fs::path(corrupt.out) / "policies" / "lift-10hz-cat-seed0.ckpt"));
}

/// Writes `o.out`/settings.json as a sweep made before the other settings were recorded: only
/// `keys`, with `o`'s values.
void write_settings_with_only(const FreqSweepOptions& o, std::initializer_list<const char*> keys) {
  fs::create_directories(o.out);
  nlohmann::json recorded = nlohmann::json::object();
  for (const char* key : keys) recorded[key] = o.to_json().at(key);
  write_file_atomic((fs::path(o.out) / "settings.json").string(), recorded.dump());
}

/// A sweep directory from before the option existed (no cat_delta_units in settings.json) was
/// made in per-step units: resumable with "step", refused with today's default.
TEST(FreqSweep, SettingsWithoutDeltaUnitsWereMadeInStepUnits) {
  testing::ScratchDir dir;
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.out = dir.file("old");
  write_settings_with_only(
      o, {"demos", "seed", "cat_preset", "cat_steps", "cat_batch", "cat_lr", "cat_overrides",
          "vq_steps", "policy_preset", "policy_steps", "policy_batch", "policy_lr"});
  ASSERT_EQ(o.cat_delta_units, "second");
  const std::string e = testing::error_of([&] { check_sweep_settings(o); });
  EXPECT_NE(e.find("cat_delta_units \"step\" (not recorded: the default then), not \"second\""),
            std::string::npos)
      << e;
  o.cat_delta_units = "step";
  EXPECT_NO_THROW(check_sweep_settings(o));
}

/// Without delta dimensions both units train the same tokenizer: a finished one is reused
/// whatever units it records (an old G1 ablation resumes under today's default).
TEST(FreqSweep, TokenizerUnitsDoNotMatterWithoutDeltaDims) {
  testing::ScratchDir dir;
  const std::string csv = dir.file("absolute.csv");
  std::string text = "episode,time,action_0,action_1\n";
  for (int e = 0; e < 2; ++e) {
    for (int t = 0; t < 60; ++t) {
      text += fmt::format("{},{:.2f},{:.4f},{:.4f}\n", e, t / 20.0, std::sin(0.3 * t + e),
                          std::cos(0.2 * t));
    }
  }
  write_file_atomic(csv, text);
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.out = dir.path();
  o.cat_preset = "tiny";
  o.cat_steps = 4;
  o.cat_batch = 4;
  o.cat_delta_units = "step";
  o.threads = 1;
  o.quiet = true;
  codec::CatTrainOptions co = sweep_tokenizer_options(o, {csv}, dir.file("cat.ckpt"));
  SweepLog log(dir.file("commands.log"), true);
  train_tokenizer_unless_done(co, "trajcat train-tokenizer", log);
  const auto trained = fs::last_write_time(co.out);
  co.delta_units = "second";
  EXPECT_NO_THROW(train_tokenizer_unless_done(co, "trajcat train-tokenizer", log));
  EXPECT_EQ(fs::last_write_time(co.out), trained);
  EXPECT_NE(read_file(dir.file("commands.log"))
                .find("skip (done): trajcat train-tokenizer --delta-units second"),
            std::string::npos);
}

TEST(FreqSweep, TokenizerDeltaUnitsReachTheTokenizer) {
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.out = "unused";
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").delta_units, "second");
  o.cat_delta_units = "step";
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").delta_units, "step");
  o.validate();
  o.cat_delta_units = "minute";
  EXPECT_THROW(o.validate(), Error);
}

TEST(FreqSweep, TokenizerBalanceReachesTheTokenizerAndIsRecorded) {
  testing::ScratchDir dir;
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.out = dir.file("sweep");
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").balance, "none");
  o.cat_balance = "files";
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").balance, "files");
  o.validate();
  EXPECT_EQ(o.to_json().at("cat_balance"), "files");
  o.cat_balance = "tasks";
  EXPECT_NE(testing::error_of([&] { o.validate(); }).find("--cat-balance 'tasks'"),
            std::string::npos);
  // A tokenizer trained elsewhere has its own weighting: asking for one here is an error.
  o.cat_balance = "files";
  o.cat_tokenizer = dir.file("cat.ckpt");
  write_file_atomic(o.cat_tokenizer, "not read by validate");
  EXPECT_NE(testing::error_of([&] { o.validate(); }).find("--cat-tokenizer"), std::string::npos);
  // A directory made before the key existed holds an unbalanced tokenizer.
  o.cat_tokenizer.clear();
  write_settings_with_only(o, {"demos", "seed", "cat_preset", "cat_steps", "cat_batch", "cat_lr",
                               "cat_overrides", "cat_delta_units", "cat_tokenizer", "vq_steps",
                               "policy_preset", "policy_steps", "policy_batch", "policy_lr"});
  const std::string e = testing::error_of([&] { check_sweep_settings(o); });
  EXPECT_NE(e.find("cat_balance \"none\" (not recorded: the default then), not \"files\""),
            std::string::npos)
      << e;
  o.cat_balance = "none";
  EXPECT_NO_THROW(check_sweep_settings(o));
}

TEST(FreqSweep, DeviceReachesTrainingAndIsChecked) {
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.out = "unused";
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").device, "cpu");
  EXPECT_EQ(device_flag("cpu"), "");
  EXPECT_EQ(device_flag("cuda:1"), " --device cuda:1");
  o.device = "cuda:0";
  EXPECT_EQ(sweep_tokenizer_options(o, {"d.hdf5"}, "cat.ckpt").device, "cuda:0");
  EXPECT_EQ(o.to_json().at("device"), "cuda:0");
  o.device = "tpu";
  EXPECT_NE(testing::error_of([&] { o.validate(); }).find("--device"), std::string::npos);
  if (!torch::cuda::is_available()) {
    o.device = "cuda";  // refused before anything is collected or trained
    EXPECT_NE(testing::error_of([&] { o.validate(); }).find("--device"), std::string::npos);
  }
}

TEST(FreqSweep, DiscreteCodecMethods) {
  testing::ScratchDir dir;
  FreqSweepOptions o;
  o.tasks = {"lift"};
  o.rates = {10};
  o.methods = {"fast", "vq", "raw"};
  o.demos = 3;
  o.episodes = 2;
  o.out = dir.file("sweep");
  o.vq_steps = 20;
  o.policy_preset = "tiny";
  o.policy_steps = 20;
  o.policy_batch = 8;
  o.threads = 1;
  o.quiet = true;
  FreqSweepResult r = run_freq_sweep(o);
  ASSERT_EQ(r.cells.size(), 3u);
  for (const char* f : {"fast.codec", "vq.codec", "policies/lift-10hz-fast-seed0.ckpt",
                        "policies/lift-10hz-vq-seed0.ckpt", "eval/lift-10hz-vq-seed0.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(o.out) / f)) << f;
  }
  EXPECT_FALSE(fs::exists(fs::path(o.out) / "cat.ckpt"));  // no cat method, no tokenizer
  EXPECT_EQ(read_file(r.table_path).find("tokenizer: preset"), std::string::npos);  // nor a line
  const auto report = nlohmann::json::parse(
      read_file((fs::path(o.out) / "eval/lift-10hz-fast-seed0.json").string()));
  EXPECT_TRUE(report.contains("undecodable_predictions"));
  const std::string log = read_file(r.log_path);
  EXPECT_NE(log.find("trajcat fit-codec --codec vq"), std::string::npos) << log;
  EXPECT_NE(log.find("--repr fast --codec"), std::string::npos) << log;
  EXPECT_NE(read_file(r.table_path).find("10 Hz vq"), std::string::npos);
  // A rerun keeps the fitted codecs.
  const auto before = fs::last_write_time(fs::path(o.out) / "vq.codec");
  run_freq_sweep(o);
  EXPECT_EQ(fs::last_write_time(fs::path(o.out) / "vq.codec"), before);
}

TEST(FreqSweep, TableShape) {
  std::vector<CellSummary> cells;
  for (double fs : {10.0, 50.0}) {
    for (const char* m : {"cat", "raw"}) {
      CellSummary c;
      c.task = "lift";
      c.fs = fs;
      c.method = m;
      c.mean = (m == std::string("cat") ? 0.8 : 0.6) + (fs > 20 ? 0.1 : 0.0);
      cells.push_back(c);
    }
  }
  const std::string md = sweep_table_markdown(cells, {"lift"}, {10, 50}, {"cat", "raw"});
  EXPECT_NE(md.find("| lift | **80.0** | 60.0 | **90.0** | 70.0 | **85.0** | 65.0 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| Avg.(Frequency) | **80.0** | 60.0 | **90.0** | 70.0 | **85.0** | 65.0 |"),
            std::string::npos)
      << md;
}

TEST(FreqSweep, AveragesOnlyOverCompleteCells) {
  // vq was run on lift only, and on lift not at 50 Hz: no average of it is shown, so a
  // one-task (or one-rate) figure is never set beside the complete ones.
  std::vector<CellSummary> cells;
  auto add = [&](const char* task, double fs, const char* m, double mean) {
    CellSummary c;
    c.task = task;
    c.fs = fs;
    c.method = m;
    c.mean = mean;
    cells.push_back(c);
  };
  for (const char* task : {"lift", "stack"}) {
    for (double fs : {10.0, 50.0}) {
      add(task, fs, "cat", 0.5);
      add(task, fs, "raw", 0.4);
    }
  }
  add("lift", 10, "vq", 0.9);
  const std::string md =
      sweep_table_markdown(cells, {"lift", "stack"}, {10, 50}, {"cat", "raw", "vq"});
  EXPECT_NE(
      md.find("| lift | 50.0 | 40.0 | **90.0** | **50.0** | 40.0 | – | **50.0** | 40.0 | – |"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| Avg.(Frequency) | **50.0** | 40.0 | – | **50.0** | 40.0 | – | **50.0** | "
                    "40.0 | – |"),
            std::string::npos)
      << md;
}

TEST(FreqSweep, StagesComposeWithoutTheDriver) {
  testing::ScratchDir dir;
  FreqSweepOptions o;
  o.tasks = {"lift", "stack"};
  o.rates = {10, 25};
  o.methods = {"cat", "raw"};
  o.episodes = 4;
  o.out = dir.file("report");
  std::filesystem::create_directories(o.out);
  std::vector<SweepCell> cells = sweep_cells(o);
  ASSERT_EQ(cells.size(), 8u);
  EXPECT_EQ(cells[1].task, "lift");
  EXPECT_EQ(cells[1].fs, 10);
  EXPECT_EQ(cells[1].method, "raw");
  EXPECT_EQ(cells[7].task, "stack");
  // The report from cells measured elsewhere (one cell missing): every file, a dash for it.
  for (size_t i = 0; i + 1 < cells.size(); ++i) {
    cells[i].evaluated = true;
    cells[i].episodes = 4;
    cells[i].successes = static_cast<int64_t>(i % 5);
    cells[i].success_rate = static_cast<double>(i % 5) / 4.0;
    for (int e = 0; e < 4; ++e) cells[i].episode_success.push_back(e < cells[i].successes);
  }
  FreqSweepResult r = write_sweep_report(o, cells);
  const std::string csv = read_file(r.csv_path);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8) << csv;  // header + evaluated
  EXPECT_NE(csv.find("lift,10,raw,0,1,4,0.2500"), std::string::npos) << csv;
  EXPECT_NE(read_file(r.table_path).find("| stack |"), std::string::npos);
  EXPECT_NE(read_file(r.table_path).find(" – |"), std::string::npos);
  const auto j = nlohmann::json::parse(read_file((fs::path(o.out) / "sweep.json").string()));
  EXPECT_EQ(j["cells"].size(), 7u);  // the one not evaluated is left out
  EXPECT_EQ(j["summary"].size(), 7u);
  EXPECT_TRUE(fs::exists(r.plot_path));

  // The log marks skipped stages.
  {
    SweepLog log(dir.file("commands.log"), /*quiet=*/true);
    log.run("trajcat sim collect --task lift");
    log.skip("trajcat eval --policy p.ckpt");
  }
  const std::string log = read_file(dir.file("commands.log"));
  EXPECT_NE(log.find("] trajcat sim collect --task lift\n"), std::string::npos) << log;
  EXPECT_NE(log.find("] skip (done): trajcat eval --policy p.ckpt\n"), std::string::npos) << log;
}

}  // namespace
}  // namespace trajcat::eval
