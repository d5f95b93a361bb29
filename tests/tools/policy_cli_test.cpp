// The policy commands end to end through the binary: sim collect → train-policy → eval, and
// their errors (missing data, corrupt checkpoint, impossible rate, unknown task).

#include <gtest/gtest.h>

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

TEST(PolicyCliTest, CollectTrainEvaluate) {
  ScratchDir dir;
  const std::string demos = dir.file("lift.hdf5"), ckpt = dir.file("raw.ckpt");
  auto collect =
      run_command(trajcat("sim collect --task lift --fs 10 --episodes 3 --out " + demos));
  ASSERT_EQ(collect.exit_code, 0) << collect.output;
  auto train = run_command(trajcat("train-policy --data " + demos +
                                   " --repr raw --preset tiny "
                                   "--steps 8 --batch 4 --threads 1 --out " +
                                   ckpt));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  EXPECT_NE(train.output.find("trained 8 steps"), std::string::npos) << train.output;
  EXPECT_TRUE(fs::exists(dir.file("raw.metrics.jsonl")));

  const std::string report = dir.file("eval.json");
  auto eval = run_command(trajcat("eval --policy " + ckpt +
                                  " --task lift --fs 10 --episodes 2 --seed 5 --quiet --json " +
                                  report + " --time-limit 2"));
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("Wilson 95%"), std::string::npos) << eval.output;
  std::ifstream in(report);
  nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["episodes"], 2);
  EXPECT_EQ(j["outcomes"].size(), 2u);
  EXPECT_EQ(j["outcomes"][0]["seed"], 5);

  // Errors: a clear message and a non-zero exit, nothing written.
  auto bad_rate = run_command(trajcat("eval --policy " + ckpt + " --task lift --fs -3"));
  EXPECT_NE(bad_rate.exit_code, 0);
  EXPECT_NE(bad_rate.output.find("--fs: -3 Hz is outside the supported rates"), std::string::npos)
      << bad_rate.output;
  auto bad_task = run_command(trajcat("eval --policy " + ckpt + " --task juggle --fs 10"));
  EXPECT_NE(bad_task.exit_code, 0);
  EXPECT_NE(bad_task.output.find("juggle"), std::string::npos) << bad_task.output;
  {
    std::fstream f(ckpt, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5a');
  }
  auto corrupt = run_command(trajcat("eval --policy " + ckpt + " --task lift --fs 10"));
  EXPECT_NE(corrupt.exit_code, 0);
  EXPECT_NE(corrupt.output.find(ckpt), std::string::npos) << corrupt.output;
  auto missing = run_command(
      trajcat("train-policy --data " + dir.file("absent.hdf5") + " --out " + dir.file("x.ckpt")));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("absent.hdf5"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(dir.file("x.ckpt")));
  auto no_tokenizer = run_command(
      trajcat("train-policy --data " + demos + " --repr cat --out " + dir.file("y.ckpt")));
  EXPECT_NE(no_tokenizer.exit_code, 0);
  EXPECT_NE(no_tokenizer.output.find("--tokenizer"), std::string::npos) << no_tokenizer.output;
}

}  // namespace
}  // namespace trajcat
