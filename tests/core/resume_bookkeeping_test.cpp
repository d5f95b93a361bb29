// Bookkeeping of interrupted runs: metrics JSONL after a resume, temporaries of a dead writer.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/progress.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(ResumeBookkeepingTest, MetricsAfterResumeHoldOneLinePerStep) {
  testing::ScratchDir dir;
  const std::string path = dir.file("t.metrics.jsonl");
  {
    JsonlWriter w(path, false);
    for (int step = 1; step <= 7; ++step) w.write({{"step", step}, {"loss", 1.0 / step}});
  }
  {
    std::ofstream(path, std::ios::app) << "{\"step\": 8, \"lo";  // cut short by a kill
  }
  // The checkpoint was written at step 5: steps 6..7 (and the torn 8) are replayed.
  {
    JsonlWriter w(path, true, 5);
    for (int step = 6; step <= 10; ++step) w.write({{"step", step}, {"loss", 1.0 / step}});
  }
  std::vector<std::string> lines = lines_of(path);
  ASSERT_EQ(lines.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(nlohmann::json::parse(lines[i])["step"], i + 1) << lines[i];
  }
}

TEST(ResumeBookkeepingTest, StaleTemporariesOfADeadWriterAreRemoved) {
  testing::ScratchDir dir;
  pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  int status = 0;
  ::waitpid(child, &status, 0);  // `child` is now a pid no process has
  const std::string stale = dir.file(".c.ckpt.tmp-" + std::to_string(child) + "-0");
  const std::string live = dir.file(".c.ckpt.tmp-" + std::to_string(::getppid()) + "-3");
  const std::string other = dir.file(".d.ckpt.tmp-" + std::to_string(child) + "-0");
  for (const auto& p : {stale, live, other}) std::ofstream(p) << "partial";
  write_file_atomic(dir.file("c.ckpt"), "new");
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));   // its writer may still be running
  EXPECT_TRUE(fs::exists(other));  // another target's
  EXPECT_EQ(read_file(dir.file("c.ckpt")), "new");
}

}  // namespace
}  // namespace trajcat
