// Frequency sweeps run in pieces (one task each) merged into one report: the cells and their
// episodes come back from each piece's files, H1 / H2 gain an "all tasks" test, and sources
// that cannot be merged are refused with the file named.

#include "trajcat/eval/sweep_merge.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/eval/closed_loop.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;

/// A finished one-task sweep in `dir` without training anything: cat succeeds on the first
/// `cat_wins` of 4 episodes, raw on the first `raw_wins`, at 10 and 25 Hz, 2 seeds each.
void write_piece(const std::string& dir, const std::string& task, int cat_wins, int raw_wins) {
  FreqSweepOptions o;
  o.tasks = {task};
  o.rates = {10, 25};
  o.methods = {"cat", "raw"};
  o.episodes = 4;
  o.train_seeds = 2;
  o.out = dir;
  fs::create_directories(fs::path(dir) / "eval");
  std::vector<SweepCell> cells = sweep_cells(o);
  for (auto& cell : cells) {
    ClosedLoopReport report;
    report.task = cell.task;
    report.fs = cell.fs;
    report.episodes = 4;
    const int wins = cell.method == "cat" ? cat_wins : raw_wins;
    for (int e = 0; e < 4; ++e) {
      EpisodeOutcome outcome;
      outcome.seed = 10000 + e;
      outcome.success = e < wins;
      outcome.failure = outcome.success ? "" : "timeout";
      outcome.time_s = 5;
      report.outcomes.push_back(outcome);
      if (outcome.success) ++report.successes;
    }
    report.success_rate = report.successes / 4.0;
    if (wins < 4) report.failures["timeout"] = 4 - wins;
    report.mean_time_to_success_s = 5;
    write_file_atomic((fs::path(dir) / "eval" / (sweep_cell_stem(cell) + ".json")).string(),
                      report.to_json().dump());
    record_cell_report(cell, report);
  }
  write_sweep_report(o, cells);
}

TEST(SweepMerge, OneReportOverPiecesWithAnAllTasksTest) {
  testing::ScratchDir dir;
  write_piece(dir.file("lift"), "lift", 4, 2);
  write_piece(dir.file("stack"), "stack", 1, 3);
  SweepMergeOptions o;
  o.sweeps = {dir.file("lift"), dir.file("stack")};
  o.out = dir.file("merged");
  o.bootstrap = 200;
  o.quiet = true;
  const FreqSweepResult r = merge_sweeps(o);
  ASSERT_EQ(r.cells.size(), 16u);
  EXPECT_EQ(r.statistics.cells.size(), 8u);  // 2 tasks × 2 rates × 2 methods
  // H1 per task and over both: lift +50 points, stack −50, all 0.
  std::map<std::string, double> h1;
  for (const auto& t : r.statistics.tests) {
    if (t.hypothesis == "H1") h1[t.task] = t.estimate;
  }
  EXPECT_NEAR(h1.at("lift"), 0.5, 1e-9);
  EXPECT_NEAR(h1.at("stack"), -0.5, 1e-9);
  EXPECT_NEAR(h1.at("all"), 0.0, 1e-9);
  const std::string table = read_file(r.table_path);
  EXPECT_NE(table.find("Merged from 2 freq-sweep run(s)"), std::string::npos) << table;
  EXPECT_NE(table.find("| lift |"), std::string::npos) << table;
  EXPECT_NE(table.find("| stack |"), std::string::npos) << table;
  const auto j = nlohmann::json::parse(read_file(dir.file("merged/sweep.json")));
  ASSERT_EQ(j["sources"].size(), 2u);
  EXPECT_EQ(j["sources"][1]["dir"], dir.file("stack"));
  EXPECT_EQ(j["options"]["tasks"], nlohmann::json({"lift", "stack"}));
  EXPECT_NE(read_file(dir.file("merged/commands.log")).find("sweep-merge --sweeps"),
            std::string::npos);
}

TEST(SweepMerge, RefusesWhatCannotBeMergedNamingTheFile) {
  testing::ScratchDir dir;
  write_piece(dir.file("a"), "lift", 4, 2);
  write_piece(dir.file("b"), "lift", 1, 3);
  SweepMergeOptions o;
  o.out = dir.file("merged");
  o.quiet = true;
  o.sweeps = {dir.file("a"), dir.file("b")};
  EXPECT_NE(testing::error_of([&] { merge_sweeps(o); }).find("task 'lift' is in both"),
            std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
  o.sweeps = {dir.file("a"), dir.file("nowhere")};
  EXPECT_NE(testing::error_of([&] { merge_sweeps(o); }).find("no sweep report"), std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
  // An evaluation report gone, then one of another task in its place.
  const std::string eval = dir.file("a/eval/lift-25hz-raw-seed1.json");
  const std::string kept = read_file(eval);
  fs::remove(eval);
  o.sweeps = {dir.file("a")};
  EXPECT_NE(testing::error_of([&] { merge_sweeps(o); }).find("lift-25hz-raw-seed1.json"),
            std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
  nlohmann::json other = nlohmann::json::parse(kept);
  other["task"] = "stack";
  write_file_atomic(eval, other.dump());
  EXPECT_NE(
      testing::error_of([&] { merge_sweeps(o); }).find("evaluates stack at 25 Hz, listed as lift"),
      std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
  write_file_atomic(eval, "{ not json");
  EXPECT_NE(testing::error_of([&] { merge_sweeps(o); }).find("cannot be read"), std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
  o.sweeps = {};
  EXPECT_NE(testing::error_of([&] { merge_sweeps(o); }).find("no sweeps to merge"),
            std::string::npos)
      << testing::error_of([&] { merge_sweeps(o); });
}

}  // namespace
}  // namespace trajcat::eval
