// Scripted experts: every task's expert succeeds on a few seeds at two rates, stays within
// the action range, produces the same motion at different rates, and varies between seeds.

#include "trajcat/sim/expert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "trajcat/core/error.h"
#include "trajcat/sim/env.h"
#include "trajcat/sim/rollout.h"

namespace trajcat::sim {
namespace {

class ExpertTaskTest : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(ExpertTaskTest, SucceedsOnAFewSeeds) {
  const auto& [task, fs] = GetParam();
  EnvConfig config;
  config.fs = fs;
  Env env(task, config);
  auto expert = make_expert(task, fs, config.controller);
  for (uint64_t seed : {21u, 22u}) {
    Rollout r = run_expert_episode(env, *expert, seed);
    EXPECT_TRUE(r.success) << task << " at " << fs << " Hz, seed " << seed;
    EXPECT_EQ(r.clipped, 0) << "the expert's actions stay within [-1, 1]";
    EXPECT_EQ(r.speed_clipped, 0) << "the expert's actions stay within the velocity limit";
    EXPECT_LT(r.duration_s, env.time_limit_s());
  }
}

INSTANTIATE_TEST_SUITE_P(Tasks, ExpertTaskTest,
                         ::testing::Combine(::testing::Values("lift", "stack", "stack3",
                                                              "peg-insert", "push", "drawer",
                                                              "place"),
                                            ::testing::Values(10.0, 50.0)),
                         [](const ::testing::TestParamInfo<ExpertTaskTest::ParamType>& info) {
                           std::string name =
                               std::get<0>(info.param) + "_" +
                               std::to_string(static_cast<int>(std::get<1>(info.param))) + "Hz";
                           for (char& c : name) {
                             if (c == '-') c = '_';
                           }
                           return name;
                         });

TEST(ExpertTest, SameMotionAtFiveTimesTheRateHasFiveTimesSmallerActions) {
  // The plan lives in seconds: the episode takes about as long at 10 and 50 Hz and each 50 Hz
  // step moves about a fifth as far, so its arm actions (per-step displacement / d_max) are
  // about five times smaller; action · d_max is the displacement the step achieves.
  double duration[2];
  double mean_action[2];
  double mean_step[2];
  const double rates[2] = {10, 50};
  for (int i = 0; i < 2; ++i) {
    EnvConfig config;
    config.fs = rates[i];
    Env env("lift", config);
    auto expert = make_expert("lift", rates[i], config.controller);
    Rollout r = record_expert_episode(env, *expert, 3);
    ASSERT_TRUE(r.success);
    duration[i] = r.duration_s;
    const data::Array2f& eef = r.episode.observations.at("eef_pos");
    double action = 0, step = 0;
    int64_t count = 0;
    for (int64_t t = 0; t + 1 < r.episode.num_frames(); ++t) {
      for (int d = 0; d < 3; ++d) {
        action += std::fabs(r.episode.actions.at(t, d));
        step += std::fabs(eef.at(t + 1, d) - eef.at(t, d));
      }
      ++count;
    }
    mean_action[i] = action / static_cast<double>(count);
    mean_step[i] = step / static_cast<double>(count);
    const double d_max = env.controller().max_step_linear();
    EXPECT_NEAR(mean_action[i] * d_max, mean_step[i], 0.2 * mean_step[i]) << rates[i] << " Hz";
  }
  EXPECT_NEAR(duration[0], duration[1], 0.15 * duration[1]);
  EXPECT_NEAR(mean_action[0] / mean_action[1], 5.0, 1.0);
  EXPECT_NEAR(mean_step[0] / mean_step[1], 5.0, 1.0);
}

TEST(ExpertTest, SeedsVaryTheDemonstration) {
  Env env("lift");
  auto expert = make_expert("lift", env.fs(), env.config().controller);
  Rollout a = record_expert_episode(env, *expert, 1);
  Rollout b = record_expert_episode(env, *expert, 2);
  EXPECT_NE(a.episode.actions.values, b.episode.actions.values);
  // Same seed, same demonstration.
  Rollout c = record_expert_episode(env, *expert, 1);
  EXPECT_EQ(a.episode.actions.values, c.episode.actions.values);
}

TEST(ExpertTest, WithoutVariabilityTheExpertStillSucceeds) {
  Env env("stack");
  ExpertConfig plain;
  plain.variability = false;
  auto expert = make_expert("stack", env.fs(), env.config().controller, plain);
  EXPECT_TRUE(run_expert_episode(env, *expert, 8).success);
}

TEST(ExpertTest, UnknownTaskIsAnError) {
  EXPECT_THROW(make_expert("juggle", 20, ControllerConfig{}), Error);
}

}  // namespace
}  // namespace trajcat::sim
