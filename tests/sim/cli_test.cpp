// `trajcat sim ...` end to end: tasks, collect → replay, render, expert-eval, one-line errors.

#include <gtest/gtest.h>

#include <filesystem>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

TEST(SimCliTest, ListsEveryTask) {
  auto r = run_command(trajcat("sim tasks"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* task : {"lift", "stack", "stack3", "peg-insert", "push", "drawer"}) {
    EXPECT_NE(r.output.find(task), std::string::npos) << r.output;
  }
  EXPECT_NE(r.output.find("eef_pos[3]"), std::string::npos) << r.output;
}

TEST(SimCliTest, CollectThenReplayIsBitExact) {
  ScratchDir dir;
  const std::string out = dir.file("lift.hdf5");
  auto r =
      run_command(trajcat("sim collect --task lift --fs 16.7 --episodes 2 --seed 9 --out " + out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 2 demonstrations"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("collect lift @ 16.7 Hz"), std::string::npos) << r.output;  // progress
  data::Dataset ds = data::load_dataset(out);
  EXPECT_EQ(ds.episodes.size(), 2u);
  EXPECT_EQ(ds.rates(), std::vector<double>({16.7}));

  r = run_command(trajcat("sim replay --max-error 0 " + out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 reproduced bit-exactly"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("success 2/2"), std::string::npos) << r.output;
}

TEST(SimCliTest, RendersAPngSheet) {
  ScratchDir dir;
  const std::string out = dir.file("push.png");
  auto r =
      run_command(trajcat("sim render --task push --fs 10 --seed 2 --width 160 --height "
                          "120 --frames 3 --out " +
                          out));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out)) << r.output;
  EXPECT_EQ(read_file(out).substr(1, 3), "PNG");
}

TEST(SimCliTest, ExpertEvalPrintsATable) {
  ScratchDir dir;
  auto r =
      run_command(trajcat("sim expert-eval --tasks lift --fs 10,25 --seeds 2 --jobs 2 "
                          "--json " +
                          dir.file("eval.json")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| lift | 2/2 (100%) | 2/2 (100%) |"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir.file("eval.json")));
}

TEST(SimCliTest, ErrorsAreOneLine) {
  ScratchDir dir;
  auto r = run_command(trajcat("sim collect --task juggle --out " + dir.file("x.hdf5")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("error: unknown task 'juggle'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir.file("x.hdf5")));
  r = run_command(trajcat("sim collect --task lift --fs 0 --out " + dir.file("x.hdf5")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("control rate 0 Hz"), std::string::npos) << r.output;
  r = run_command(trajcat("sim replay " + dir.file("missing.hdf5")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
}

}  // namespace
}  // namespace trajcat
