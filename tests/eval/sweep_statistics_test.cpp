// Sweep statistics: seed means, the two-stage bootstrap interval (seed variance widens it), the
// paired H1/H2 statistics and their verdicts, determinism and the input checks.

#include "trajcat/eval/sweep_statistics.h"

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "trajcat/eval/freq_sweep.h"

namespace trajcat::eval {
namespace {

/// A policy's evaluation: `successes` of `episodes`, the first episodes succeeding.
SweepCell cell(const std::string& task, double fs, const std::string& method, uint64_t seed,
               int successes, int episodes) {
  SweepCell c;
  c.task = task;
  c.fs = fs;
  c.method = method;
  c.train_seed = seed;
  c.evaluated = true;
  c.episodes = episodes;
  c.successes = successes;
  c.success_rate = static_cast<double>(successes) / episodes;
  c.mean_time_to_success_s = successes > 0 ? 2.0 + seed : 0.0;
  for (int e = 0; e < episodes; ++e) c.episode_success.push_back(e < successes ? 1 : 0);
  if (successes < episodes) c.failures["never_grasped"] = episodes - successes;
  return c;
}

const CellSummary& find(const SweepStatistics& s, const std::string& task, double fs,
                        const std::string& method) {
  for (const auto& c : s.cells) {
    if (c.task == task && c.fs == fs && c.method == method) return c;
  }
  throw std::runtime_error("no such cell");
}

const HypothesisTest& test(const SweepStatistics& s, const std::string& h, const std::string& t) {
  for (const auto& x : s.tests) {
    if (x.hypothesis == h && x.task == t) return x;
  }
  throw std::runtime_error("no such test");
}

TEST(SweepStatistics, CertainOutcomesGiveDegenerateIntervalsAndAClearVerdict) {
  std::vector<SweepCell> cells;
  for (double fs : {10.0, 50.0}) {
    for (uint64_t k = 0; k < 3; ++k) {
      cells.push_back(cell("lift", fs, "cat", k, 20, 20));
      cells.push_back(cell("lift", fs, "raw", k, 0, 20));
    }
  }
  const SweepStatistics s = summarize_sweep(cells, {"lift"}, {10, 50}, {"cat", "raw"}, 500);
  ASSERT_EQ(s.cells.size(), 4u);
  const CellSummary& c = find(s, "lift", 10, "cat");
  EXPECT_EQ(c.seeds, 3);
  EXPECT_EQ(c.episodes, 60);
  EXPECT_EQ(c.successes, 60);
  EXPECT_DOUBLE_EQ(c.mean, 1.0);
  EXPECT_DOUBLE_EQ(c.ci.low, 1.0);
  EXPECT_DOUBLE_EQ(c.ci.high, 1.0);
  EXPECT_NEAR(c.mean_time_to_success_s, 3.0, 1e-12);  // (2 + 3 + 4) / 3, equal successes
  EXPECT_EQ(find(s, "lift", 50, "raw").failures.at("never_grasped"), 60);
  const HypothesisTest& h1 = test(s, "H1", "lift");
  EXPECT_DOUBLE_EQ(h1.estimate, 1.0);
  EXPECT_DOUBLE_EQ(h1.ci.low, 1.0);
  EXPECT_NE(h1.verdict.find("cat ahead"), std::string::npos) << h1.verdict;
  const HypothesisTest& h2 = test(s, "H2", "lift");
  EXPECT_DOUBLE_EQ(h2.estimate, 0.0);
  EXPECT_NE(h2.verdict.find("no difference"), std::string::npos) << h2.verdict;
}

TEST(SweepStatistics, SeedVarianceWidensTheInterval) {
  // Same mean (50 %) and episodes; seeds that disagree must give a wider interval than seeds
  // that agree, and wider than a binomial interval on the pooled episodes.
  std::vector<SweepCell> cells = {
      cell("lift", 10, "cat", 0, 20, 100), cell("lift", 10, "cat", 1, 50, 100),
      cell("lift", 10, "cat", 2, 80, 100), cell("lift", 10, "raw", 0, 50, 100),
      cell("lift", 10, "raw", 1, 50, 100), cell("lift", 10, "raw", 2, 50, 100)};
  const SweepStatistics s = summarize_sweep(cells, {"lift"}, {10}, {"cat", "raw"}, 2000, 7);
  const CellSummary& spread = find(s, "lift", 10, "cat");
  const CellSummary& agree = find(s, "lift", 10, "raw");
  EXPECT_DOUBLE_EQ(spread.mean, 0.5);
  EXPECT_DOUBLE_EQ(agree.mean, 0.5);
  EXPECT_EQ(spread.per_seed, (std::vector<double>{0.2, 0.5, 0.8}));
  const double wide = spread.ci.high - spread.ci.low;
  const double narrow = agree.ci.high - agree.ci.low;
  const Interval pooled = wilson_interval(150, 300);
  EXPECT_GT(wide, 1.5 * narrow) << wide << " vs " << narrow;
  EXPECT_GT(wide, pooled.high - pooled.low);
  for (const CellSummary* c : {&spread, &agree}) {
    EXPECT_LT(c->ci.low, c->mean);
    EXPECT_GT(c->ci.high, c->mean);
  }
  // Agreeing seeds of 100 episodes: about the binomial width of 300 pooled episodes.
  EXPECT_NEAR(narrow, pooled.high - pooled.low, 0.03);
  // H1 with equal means: an interval around 0 and no verdict either way.
  const HypothesisTest& h1 = test(s, "H1", "lift");
  EXPECT_NEAR(h1.estimate, 0.0, 1e-12);
  EXPECT_LT(h1.ci.low, 0.0);
  EXPECT_GT(h1.ci.high, 0.0);
  EXPECT_NE(h1.verdict.find("no difference"), std::string::npos);
  // One rate: H2 cannot be formed.
  for (const auto& t : s.tests) EXPECT_NE(t.hypothesis, "H2");
}

TEST(SweepStatistics, FlatAgainstSwingingRatesAndTheOverallRow) {
  std::vector<SweepCell> cells;
  const std::vector<double> rates = {10, 16.7, 25, 50};
  for (const char* task : {"lift", "stack"}) {
    for (size_t r = 0; r < rates.size(); ++r) {
      for (uint64_t k = 0; k < 3; ++k) {
        cells.push_back(cell(task, rates[r], "cat", k, 50, 100));
        cells.push_back(cell(task, rates[r], "raw", k, r % 2 == 0 ? 90 : 10, 100));
      }
    }
  }
  const SweepStatistics s =
      summarize_sweep(cells, {"lift", "stack"}, rates, {"cat", "raw"}, 1000, 3);
  const HypothesisTest& h2 = test(s, "H2", "lift");
  EXPECT_NEAR(h2.estimate, 0.4, 1e-12);  // raw's std over rates 0.4, cat's 0
  EXPECT_GT(h2.ci.low, 0.3);
  EXPECT_NE(h2.verdict.find("cat varies less"), std::string::npos) << h2.verdict;
  EXPECT_NEAR(test(s, "H1", "lift").estimate, 0.0, 1e-12);  // both average 50 %
  const HypothesisTest& all = test(s, "H2", "all");
  EXPECT_NEAR(all.estimate, 0.4, 1e-12);
  EXPECT_EQ(s.tests.size(), 6u);  // H1 and H2 for lift, stack, all

  // Deterministic for a seed, different for another.
  const SweepStatistics again =
      summarize_sweep(cells, {"lift", "stack"}, rates, {"cat", "raw"}, 1000, 3);
  EXPECT_EQ(again.cells[0].ci.low, s.cells[0].ci.low);
  EXPECT_EQ(again.tests[0].ci.high, s.tests[0].ci.high);
}

TEST(SweepStatistics, MissingCellsAndBadInput) {
  std::vector<SweepCell> cells = {cell("lift", 10, "cat", 0, 5, 10)};
  SweepCell pending = cell("lift", 10, "raw", 0, 5, 10);
  pending.evaluated = false;
  cells.push_back(pending);
  const SweepStatistics s = summarize_sweep(cells, {"lift"}, {10}, {"cat", "raw"}, 100);
  EXPECT_EQ(s.cells.size(), 1u);  // the raw cell is not evaluated
  EXPECT_TRUE(s.tests.empty());   // no pair to compare

  EXPECT_NE(testing::error_of([&] {
              summarize_sweep(cells, {"lift"}, {10}, {"cat"}, 10);
            }).find("bootstrap resamples"),
            std::string::npos);
  std::vector<SweepCell> broken = {cell("lift", 10, "cat", 4, 5, 10)};
  broken[0].episode_success.pop_back();
  const std::string e =
      testing::error_of([&] { summarize_sweep(broken, {"lift"}, {10}, {"cat"}, 100); });
  EXPECT_NE(e.find("lift 10 Hz cat seed 4 has 9 episode outcomes for 10 episodes"),
            std::string::npos)
      << e;
}

}  // namespace
}  // namespace trajcat::eval
