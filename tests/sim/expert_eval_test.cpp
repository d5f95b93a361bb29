// The expert success table: cells in the order given, markdown layout, JSON, bad input.

#include "trajcat/sim/expert_eval.h"

#include <gtest/gtest.h>

#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

TEST(ExpertEvalTest, RunsEveryCellOnWorkerThreads) {
  ExpertEvalOptions options;
  options.tasks = {"lift", "push"};
  options.rates = {10, 25};
  options.seeds = 2;
  options.first_seed = 40;
  options.threads = 2;
  int reports = 0;
  auto cells = evaluate_experts(options, [&](const ExpertEvalCell&, int done, int total) {
    ++reports;
    EXPECT_LE(done, total);
    EXPECT_EQ(total, 4);
  });
  EXPECT_EQ(reports, 4);
  ASSERT_EQ(cells.size(), 4u);
  EXPECT_EQ(cells[0].task, "lift");
  EXPECT_EQ(cells[0].fs, 10);
  EXPECT_EQ(cells[3].task, "push");
  EXPECT_EQ(cells[3].fs, 25);
  for (const auto& c : cells) {
    EXPECT_EQ(c.seeds, 2);
    EXPECT_EQ(c.successes, 2) << c.task << " " << c.fs;
    EXPECT_GT(c.mean_duration_s, 1.0);
  }
  const std::string table = expert_table_markdown(cells);
  EXPECT_NE(table.find("| task | 10 Hz | 25 Hz |"), std::string::npos) << table;
  EXPECT_NE(table.find("| lift | 2/2 (100%) | 2/2 (100%) |"), std::string::npos) << table;
  nlohmann::json j = to_json(cells);
  EXPECT_EQ(j.size(), 4u);
  EXPECT_EQ(j[1]["success_rate"], 1.0);
}

TEST(ExpertEvalTest, BadInputFailsBeforeAnyWork) {
  ExpertEvalOptions options;
  options.tasks = {"lift", "juggle"};
  options.rates = {10};
  EXPECT_THROW(evaluate_experts(options), Error);
  options.tasks = {"lift"};
  options.rates = {10, 0};
  EXPECT_THROW(evaluate_experts(options), Error);
  options.rates = {};
  EXPECT_THROW(evaluate_experts(options), Error);
}

}  // namespace
}  // namespace trajcat::sim
