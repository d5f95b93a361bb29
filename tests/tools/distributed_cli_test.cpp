// Data-parallel training through the binary: `--nproc 2` trains with rank 0 alone writing, a
// rank that fails or is killed stops the job with a clear error, and a rank whose peers never
// start gives up after the rendezvous timeout.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

std::string write_csv(const ScratchDir& dir) {
  std::ofstream out(dir.file("demo.csv"));
  out << "episode,time,action_0,action_1\n";
  for (int e = 0; e < 3; ++e) {
    for (int t = 0; t < 50; ++t) {
      double s = t / 20.0;
      out << e << "," << s << "," << std::sin(s + e) << "," << std::cos(0.5 * s) * (1 + e) << "\n";
    }
  }
  return dir.file("demo.csv");
}

std::string train_args(const ScratchDir& dir, int steps, int batch = 8) {
  return "train-tokenizer --data " + write_csv(dir) + " --out " + dir.file("cat.ckpt") +
         " --preset tiny --fs-mix 10,20 --steps " + std::to_string(steps) + " --batch " +
         std::to_string(batch) + " --episodes 0-1 --val-episodes 2 --val-every 6 --threads 1";
}

bool no_c10d(const testing::CommandResult& r) {
  return r.output.find("has no c10d") != std::string::npos;
}

TEST(DistributedCliTest, TwoLocalRanksTrainRankZeroAloneWritesAndOneProcessResumes) {
  ScratchDir dir;
  auto r = run_command(trajcat(train_args(dir, 12) + " --stop-at 6 --nproc 2"));
  if (no_c10d(r)) GTEST_SKIP() << "this build has no c10d";
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // One summary: rank 0's.
  const auto first = r.output.find("held-out 10 Hz");
  ASSERT_NE(first, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("held-out 10 Hz", first + 1), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir.file("cat.ckpt")));
  auto resumed = run_command(trajcat(train_args(dir, 12) + " --resume"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("trained 12 steps"), std::string::npos) << resumed.output;
  // One metrics line per step, written by rank 0 and then the resumed process.
  std::ifstream in(dir.file("cat.metrics.jsonl"));
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) {
    ++lines;
    EXPECT_EQ(nlohmann::json::parse(line)["step"].get<int>(), lines);
  }
  EXPECT_EQ(lines, 12);
}

TEST(DistributedCliTest, ARankThatFailsStopsTheJob) {
  ScratchDir dir;
  // A global batch of 1 cannot be split over 2 ranks: both fail, the launcher reports it.
  auto r = run_command(trajcat(train_args(dir, 4, 1) + " --nproc 2"));
  if (no_c10d(r)) GTEST_SKIP() << "this build has no c10d";
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot be split over 2 ranks"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("trajcat: error: --nproc 2: rank"), std::string::npos) << r.output;
}

TEST(DistributedCliTest, AKilledRankStopsTheOthers) {
  ScratchDir dir;
  // Kill rank 1 (a child of the launcher) while it trains; the launcher must stop rank 0 and
  // fail, well before the 100000 steps would end.
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_command("( " + trajcat(train_args(dir, 100000) + " --nproc 2 --quiet") +
                       " & p=$!; for i in $(seq 100); do sleep 0.2; "
                       "[ -s " +
                       dir.file("cat.metrics.jsonl") +
                       " ] && break; done; "
                       "kill -9 $(pgrep -P $p | tail -n 1); wait $p )");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (no_c10d(r)) GTEST_SKIP() << "this build has no c10d";
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("rank 1 was killed by signal 9"), std::string::npos) << r.output;
  EXPECT_LT(wall, 60.0);
}

TEST(DistributedCliTest, ARankWhosePeersNeverStartGivesUp) {
  ScratchDir dir;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_command("RANK=0 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=29731 " +
                       trajcat(train_args(dir, 4) + " --dist-timeout 2"));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (no_c10d(r)) GTEST_SKIP() << "this build has no c10d";
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("rendezvous at 127.0.0.1:29731 failed"), std::string::npos) << r.output;
  EXPECT_LT(wall, 30.0);
  EXPECT_FALSE(fs::exists(dir.file("cat.ckpt")));
}

}  // namespace
}  // namespace trajcat
