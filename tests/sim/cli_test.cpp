// `trajcat sim ...` end to end: tasks, collect → replay, collect → `trajcat resample` → replay at
// the new rate, render, expert-eval, one-line errors.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/rollout.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

TEST(SimCliTest, ListsEveryTask) {
  auto r = run_command(trajcat("sim tasks"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* task : {"lift", "stack", "stack3", "peg-insert", "push", "drawer", "place"}) {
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

double distance(const data::Array2f& a, int64_t row, const std::vector<float>& b) {
  double sum = 0;
  for (int64_t c = 0; c < a.cols; ++c) sum += std::pow(a.at(row, c) - b[static_cast<size_t>(c)], 2);
  return std::sqrt(sum);
}

TEST(SimCliTest, ResampledDemoReplaysAtTheNewRateToTheSamePose) {
  // The arm actions are per-step displacements (kind delta): `trajcat resample` integrates and
  // re-differences them, so a 10 Hz demonstration resampled to 50 Hz and replayed open loop at
  // 50 Hz from the same initial state follows the same path. Compared at the time of the last
  // 10 Hz action (the resampled file's last row carries a whole 10 Hz step's remaining motion).
  // Not exactly: each step falls a little short of its displacement (the arm lags the moving
  // reference, and the next step starts from the measured pose), about 4 % of the path at 10 Hz
  // and 8 % at 50 Hz in free space, so open loop the 50 Hz replay falls behind. Measured on seeds
  // 30–37: lift 5–14 mm (eef and cube), push 4–50 mm (the block magnifies a contact offset).
  // The asserts take seeds 30 and 31 (lift ≤ 10 mm, push ≤ 27 mm) with margin.
  ScratchDir dir;
  for (const std::string task : {"lift", "push"}) {
    const std::string slow_path = dir.file(task + "-10.hdf5");
    const std::string fast_path = dir.file(task + "-50.hdf5");
    auto r = run_command(trajcat("sim collect --task " + task +
                                 " --fs 10 --episodes 2 --seed 30 --out " + slow_path));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = run_command(trajcat("resample " + slow_path + " " + fast_path + " --fs 50"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    data::Dataset slow = data::load_dataset(slow_path);
    data::Dataset fast = data::load_dataset(fast_path);
    ASSERT_EQ(fast.episodes.size(), slow.episodes.size());
    for (size_t i = 0; i < slow.episodes.size(); ++i) {
      const data::Episode& a = slow.episodes[i];
      const data::Episode& b = fast.episodes[i];
      EXPECT_EQ(b.kind(0), data::ActionKind::kDelta);
      EXPECT_EQ(b.kind(6), data::ActionKind::kGripper);
      const int64_t T = a.num_frames();
      ASSERT_EQ(b.num_frames(), 5 * (T - 1) + 1);
      std::string name;
      sim::EnvConfig config = sim::env_config_from_episode(b, &name);
      EXPECT_DOUBLE_EQ(config.fs, 50.0);
      EXPECT_DOUBLE_EQ(config.controller.reference_rate, 10.0);
      sim::Env env(name, config);
      const data::Array2f& states = b.observations.at("states");
      ASSERT_EQ(std::vector<float>(states.row(0), states.row(0) + states.cols),
                std::vector<float>(a.observations.at("states").row(0),
                                   a.observations.at("states").row(0) + states.cols));
      env.set_state(std::vector<float>(states.row(0), states.row(0) + states.cols));
      for (int64_t t = 0; t + 1 < b.num_frames(); ++t) {
        sim::Action action;
        for (int d = 0; d < sim::kActionDim; ++d) action[d] = b.actions.at(t, d);
        sim::StepResult step = env.step(action);
        ASSERT_EQ(step.info.speed_clipped, 0) << a.where() << " step " << t;
      }
      sim::Observation obs = env.observe();
      const std::string object = task == "lift" ? "cube" : "block";
      const double eef_error = distance(a.observations.at("eef_pos"), T - 1, obs.at("eef_pos"));
      const double object_error =
          distance(a.observations.at(object + "_pos"), T - 1, obs.at(object + "_pos"));
      std::printf("%s episode %zu: %lld steps at 10 Hz; eef %.2f mm, %s %.2f mm apart\n",
                  task.c_str(), i, static_cast<long long>(T), 1e3 * eef_error, object.c_str(),
                  1e3 * object_error);
      const double tolerance = task == "lift" ? 0.02 : 0.04;  // m
      EXPECT_LT(eef_error, tolerance) << a.where();
      EXPECT_LT(object_error, tolerance) << a.where();
    }
  }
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
  // Refused while the flags are parsed, with the accepted range (tools/trajcat/flag_checks.h).
  EXPECT_NE(r.output.find("--fs: 0 Hz is outside the supported rates"), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir.file("x.hdf5")));
  r = run_command(trajcat("sim replay " + dir.file("missing.hdf5")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
}

}  // namespace
}  // namespace trajcat
