// experiment ablate at a tiny budget: every variant of a study gets its reconstruction and its
// closed-loop figures, the report has the paper's layout, a rerun skips every stage, and
// unknown studies or nothing to measure are refused.

#include "trajcat/eval/ablation.h"

#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/collect.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;

AblationOptions tiny(const testing::ScratchDir& dir) {
  sim::CollectOptions c;
  c.task = "lift";
  c.fs = 20;
  c.episodes = 4;
  c.seed = 500;
  c.quiet = true;
  const std::string real = dir.file("real.hdf5");
  if (!fs::exists(real)) data::save_dataset(sim::collect_demonstrations(c).dataset, real);
  AblationOptions o;
  o.out = dir.file("ablate");
  o.recon_data = {real};
  o.recon_train_episodes = "0-2";
  o.recon_test_episodes = "3";
  o.recon_rates = {10, 40};
  o.tasks = {"lift"};
  o.rates = {10};
  o.demos = 3;
  o.episodes = 2;
  o.train_seeds = 1;
  o.cat_preset = "tiny";
  o.cat_steps = 6;
  o.cat_batch = 8;
  o.policy_preset = "tiny";
  o.policy_steps = 6;
  o.policy_batch = 8;
  o.threads = 1;
  o.quiet = true;
  return o;
}

TEST(Ablation, Variants) {
  const auto all = ablation_variants({"pos", "k", "lambda", "mask"});
  ASSERT_EQ(all.size(), 1u + 2 + 3 + 3 + 1);
  EXPECT_TRUE(all[0].reference);
  EXPECT_EQ(all[1].overrides, nlohmann::json({{"pos_encoding", "learned"}}));
  EXPECT_EQ(all[2].overrides, nlohmann::json({{"pos_encoding", "none"}}));
  EXPECT_EQ(all[3].overrides, nlohmann::json({{"num_latents", 1}}));
  EXPECT_EQ(all.back().overrides, nlohmann::json({{"decoder_mask", "full"}}));
  EXPECT_NE(testing::error_of([] { ablation_variants({"depth"}); }).find("unknown study 'depth'"),
            std::string::npos);
}

TEST(Ablation, TinyEndToEndAndResume) {
  testing::ScratchDir dir;
  AblationOptions o = tiny(dir);
  o.studies = {"k", "pos"};
  const AblationResult r = run_ablation(o);
  ASSERT_EQ(r.rows.size(), 1u + 3 + 2);
  for (const auto& row : r.rows) {
    EXPECT_EQ(row.recon.size(), 2u) << row.variant.name;
    for (const auto& [fs, nmse] : row.recon) EXPECT_TRUE(std::isfinite(nmse)) << row.variant.name;
    ASSERT_EQ(row.success.size(), 1u) << row.variant.name;
    EXPECT_EQ(row.success[0].episodes, 2);
    EXPECT_TRUE(fs::exists(fs::path(o.out) / "sweeps" / row.variant.name / "cat.ckpt"));
    EXPECT_TRUE(fs::exists(fs::path(o.out) / "recon" / row.variant.name / "recon.json"));
  }
  // The variant's setting reached its tokenizers.
  const auto k8 =
      nlohmann::json::parse(read_file((fs::path(o.out) / "sweeps/k8/settings.json").string()));
  EXPECT_EQ(k8["cat_overrides"]["num_latents"], 8);
  const std::string table = read_file(r.table_path);
  EXPECT_NE(table.find("### Number of latent tokens K"), std::string::npos) << table;
  EXPECT_NE(table.find("### Positional encoding"), std::string::npos) << table;
  EXPECT_NE(table.find("| K = 2 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| no positions |"), std::string::npos) << table;
  EXPECT_NE(table.find("(reference)"), std::string::npos) << table;
  EXPECT_NE(table.find("NMSE 40 Hz"), std::string::npos) << table;
  EXPECT_NE(table.find("lift 10 Hz (%)"), std::string::npos) << table;
  EXPECT_TRUE(fs::exists(r.plot_path));
  EXPECT_TRUE(fs::exists(fs::path(o.out) / "ablation.json"));
  // The demonstrations are shared (hard links or copies of one set).
  EXPECT_TRUE(fs::exists(fs::path(o.out) / "demos/lift-10hz.hdf5"));
  EXPECT_TRUE(fs::exists(fs::path(o.out) / "sweeps/k2/demos/lift-10hz.hdf5"));

  // Rerun: nothing trained again, same report.
  const auto before = fs::last_write_time(fs::path(o.out) / "recon/k2/cat.ckpt");
  const AblationResult again = run_ablation(o);
  EXPECT_EQ(fs::last_write_time(fs::path(o.out) / "recon/k2/cat.ckpt"), before);
  EXPECT_EQ(read_file(again.table_path), table);

  // Closed loop restored from each sweep's committed settings.json and eval/: the same success
  // rows, and no demonstration collected.
  AblationOptions loop = o;
  loop.recon_data.clear();
  loop.out = dir.file("restored");
  const auto restore = [&](const std::string& name) {
    const fs::path from = fs::path(o.out) / "sweeps" / name;
    const fs::path to = fs::path(loop.out) / "sweeps" / name;
    fs::create_directories(to);
    fs::copy(from / "settings.json", to / "settings.json", fs::copy_options::skip_existing);
    fs::copy(from / "eval", to / "eval", fs::copy_options::recursive);
  };
  for (const auto& row : r.rows) {
    if (row.variant.name != "k8") restore(row.variant.name);
  }
  // --report-only with k8 missing: k8 "not finished", nothing trained for it.
  AblationOptions report = loop;
  report.report_only = true;
  const AblationResult partial = run_ablation(report);
  ASSERT_EQ(partial.rows.size(), r.rows.size());
  for (const auto& row : partial.rows) {
    EXPECT_EQ(row.finished, row.variant.name != "k8") << row.variant.name;
    EXPECT_EQ(row.success.size(), row.variant.name == "k8" ? 0u : 1u) << row.variant.name;
  }
  EXPECT_FALSE(fs::exists(fs::path(loop.out) / "sweeps/k8/cat.ckpt"));
  EXPECT_NE(read_file(partial.table_path).find("| K = 8 | not finished |"), std::string::npos)
      << read_file(partial.table_path);
  // ... and with no reconstruction measured yet: every variant "not finished", nothing trained.
  AblationOptions empty = o;
  empty.out = dir.file("empty");
  empty.tasks.clear();
  empty.report_only = true;
  for (const auto& row : run_ablation(empty).rows) {
    EXPECT_FALSE(row.finished) << row.variant.name;
    EXPECT_TRUE(row.recon.empty()) << row.variant.name;
  }
  EXPECT_FALSE(fs::exists(fs::path(empty.out) / "recon/reference/cat.ckpt"));
  restore("k8");
  const AblationResult restored = run_ablation(loop);
  ASSERT_EQ(restored.rows.size(), r.rows.size());
  for (size_t i = 0; i < r.rows.size(); ++i) {
    ASSERT_EQ(restored.rows[i].success.size(), r.rows[i].success.size());
    EXPECT_EQ(restored.rows[i].success[0].successes, r.rows[i].success[0].successes);
  }
  EXPECT_FALSE(fs::exists(fs::path(loop.out) / "demos/lift-10hz.hdf5"));

  // The reconstructions (the arm's delta dims, per second by default) are not reused by a run
  // in step units: recon/settings.json names the setting.
  AblationOptions step = o;
  step.cat_delta_units = "step";
  step.tasks.clear();
  const std::string e = testing::error_of([&] { run_ablation(step); });
  EXPECT_NE(e.find("holds reconstructions made with cat_delta_units \"second\", not \"step\""),
            std::string::npos)
      << e;
  EXPECT_EQ(fs::last_write_time(fs::path(o.out) / "recon/k2/cat.ckpt"), before);

  // Reconstruction restored from the committed recon.json files and recon/settings.json: the
  // same figures, no tokenizer trained.
  AblationOptions recon = o;
  recon.tasks.clear();
  recon.out = dir.file("restored-recon");
  fs::create_directories(fs::path(recon.out) / "recon");
  fs::copy(fs::path(o.out) / "recon/settings.json", fs::path(recon.out) / "recon/settings.json");
  for (const auto& row : r.rows) {
    const fs::path to = fs::path(recon.out) / "recon" / row.variant.name;
    fs::create_directories(to);
    fs::copy(fs::path(o.out) / "recon" / row.variant.name / "recon.json", to / "recon.json");
  }
  const AblationResult again_recon = run_ablation(recon);
  for (size_t i = 0; i < r.rows.size(); ++i) {
    EXPECT_EQ(again_recon.rows[i].recon, r.rows[i].recon) << r.rows[i].variant.name;
    EXPECT_FALSE(fs::exists(fs::path(recon.out) / "recon" / r.rows[i].variant.name / "cat.ckpt"));
  }
}

TEST(Ablation, RefusesNothingToMeasure) {
  testing::ScratchDir dir;
  AblationOptions o = tiny(dir);
  o.recon_data.clear();
  o.tasks.clear();
  EXPECT_NE(testing::error_of([&] { run_ablation(o); }).find("nothing to measure"),
            std::string::npos);
  o = tiny(dir);
  o.studies = {"width"};
  EXPECT_NE(testing::error_of([&] { run_ablation(o); }).find("unknown study"), std::string::npos);
  o = tiny(dir);
  o.cat_delta_units = "minute";
  EXPECT_NE(testing::error_of([&] { run_ablation(o); }).find("--cat-delta-units 'minute'"),
            std::string::npos);
  o.cat_delta_units = "second";
  EXPECT_NO_THROW(o.validate());
  EXPECT_EQ(o.to_json()["cat_delta_units"], "second");
}

}  // namespace
}  // namespace trajcat::eval
