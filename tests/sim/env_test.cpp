// The environment: observation streams, determinism for a seed, bad actions (NaN/Inf → error,
// out of range or faster than the velocity limit → clipped and counted), time limits, state
// round trips.

#include "trajcat/sim/env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "trajcat/core/error.h"
#include "trajcat/sim/expert.h"

namespace trajcat::sim {
namespace {

EnvConfig at_rate(double fs) {
  EnvConfig config;
  config.fs = fs;
  return config;
}

std::vector<std::vector<float>> expert_trajectory(const std::string& task, double fs, uint64_t seed,
                                                  int max_steps) {
  EnvConfig config;
  config.fs = fs;
  Env env(task, config);
  auto expert = make_expert(task, fs, config.controller);
  Observation obs = env.reset(seed);
  expert->reset(seed);
  std::vector<std::vector<float>> states = {env.state()};
  for (int k = 0; k < max_steps; ++k) {
    StepResult r = env.step(expert->act(obs));
    obs = r.obs;
    states.push_back(env.state());
    if (r.done) break;
  }
  return states;
}

TEST(EnvTest, EveryTaskHasTheRobotStreams) {
  for (const std::string& task : task_names()) {
    Env env(task);
    Observation obs = env.reset(1);
    EXPECT_EQ(obs.at("eef_pos").size(), 3u) << task;
    EXPECT_EQ(obs.at("eef_quat").size(), 4u) << task;
    EXPECT_EQ(obs.at("gripper_opening").size(), 1u) << task;
    EXPECT_EQ(obs.at("joint_pos").size(), 7u) << task;
    EXPECT_EQ(obs.at("joint_vel").size(), 7u) << task;
    EXPECT_GE(obs.at("goal").size(), 3u) << task;
    const auto& q = obs.at("eef_quat");
    EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-5) << task;
    EXPECT_NEAR(obs.at("gripper_opening")[0], 0.08, 1e-6) << task;  // starts open
    EXPECT_GT(env.max_steps(), 0) << task;
  }
}

TEST(EnvTest, SameSeedGivesBitIdenticalTrajectory) {
  // Two separate environments, so nothing carries over between the runs.
  auto a = expert_trajectory("stack", 25, 5, 120);
  auto b = expert_trajectory("stack", 25, 5, 120);
  ASSERT_EQ(a.size(), b.size());
  for (size_t t = 0; t < a.size(); ++t) ASSERT_EQ(a[t], b[t]) << "step " << t;
  auto c = expert_trajectory("stack", 25, 6, 1);
  EXPECT_NE(a[0], c[0]);  // another seed, another initial state
}

TEST(EnvTest, ResetIsRepeatable) {
  Env env("peg-insert");
  std::vector<float> first = env.state();
  env.reset(11);
  std::vector<float> s11 = env.state();
  for (int k = 0; k < 5; ++k) env.step({0.5f, 0, 0, 0, 0, 0, 1});
  env.reset(11);
  EXPECT_EQ(env.state(), s11);
  EXPECT_EQ(env.steps(), 0);
}

TEST(EnvTest, NonFiniteActionIsAnError) {
  Env env("lift");
  env.reset(0);
  Action a{};
  a[3] = std::numeric_limits<float>::quiet_NaN();
  try {
    env.step(a);
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("component 3 (drx)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("step 0"), std::string::npos) << e.what();
  }
  a[3] = 0;
  a[6] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(env.step(a), Error);
  EXPECT_EQ(env.steps(), 0);  // nothing was applied
}

TEST(EnvTest, OutOfRangeActionsAreClippedAndCounted) {
  Env env("lift", at_rate(10));  // f_ref: the velocity limit is the [-1, 1] range
  env.reset(0);
  StepResult r = env.step({2.0f, 0, 0, 0, 0, -3.0f, 0.5f});
  EXPECT_EQ(r.info.clipped, 2);
  EXPECT_EQ(r.info.clipped_total, 2);
  EXPECT_EQ(r.info.speed_clipped, 0);
  r = env.step({0, 1.5f, 0, 0, 0, 0, 0});
  EXPECT_EQ(r.info.clipped, 1);
  EXPECT_EQ(r.info.clipped_total, 3);
  // A clipped component acts like its limit.
  Env a("lift"), b("lift");
  a.reset(2);
  b.reset(2);
  a.step({5.0f, 0, 0, 0, 0, 0, -1});
  b.step({1.0f, 0, 0, 0, 0, 0, -1});
  EXPECT_EQ(a.state(), b.state());
}

TEST(EnvTest, FasterThanTheVelocityLimitIsClippedAndCounted) {
  // At 50 Hz an arm component beyond f_ref / fs = 0.2 would move faster than v_max (w_max).
  Env env("lift", at_rate(50));
  EXPECT_DOUBLE_EQ(env.controller().speed_limit(), 0.2);
  env.reset(0);
  StepResult r = env.step({0.2f, 0.1f, -0.2f, 0, 0, 0, 1.0f});  // within the limit
  EXPECT_EQ(r.info.clipped, 0);
  EXPECT_EQ(r.info.speed_clipped, 0);
  r = env.step({0.5f, 0, -2.0f, 0, 0.3f, 0, 1.0f});  // the gripper is not speed-limited
  EXPECT_EQ(r.info.clipped, 1);
  EXPECT_EQ(r.info.speed_clipped, 3);
  EXPECT_EQ(r.info.speed_clipped_total, 3);
  env.reset(0);
  EXPECT_EQ(env.step({0, 0, 0, 0, 0, 0, -1}).info.speed_clipped_total, 0);  // reset clears it
  // A speed-clipped component acts like the limit.
  Env a("lift", at_rate(50)), b("lift", at_rate(50));
  a.reset(2);
  b.reset(2);
  a.step({0.9f, 0, 0, 0, 0, -0.4f, -1});
  b.step({0.2f, 0, 0, 0, 0, -0.2f, -1});
  EXPECT_EQ(a.state(), b.state());
}

TEST(EnvTest, TimeLimitEndsTheEpisode) {
  EnvConfig config;
  config.fs = 10;
  config.time_limit_s = 0.5;
  Env env("push", config);
  env.reset(0);
  EXPECT_EQ(env.max_steps(), 5);
  StepResult r;
  for (int k = 0; k < 5; ++k) {
    EXPECT_FALSE(r.done);
    r = env.step({0, 0, 0, 0, 0, 0, -1});
  }
  EXPECT_TRUE(r.done);
  EXPECT_TRUE(r.info.time_limit);
  EXPECT_FALSE(r.info.success);
  EXPECT_DOUBLE_EQ(r.info.time_s, 0.5);
  EXPECT_EQ(r.reward, 0.0);
}

TEST(EnvTest, StateRoundTripsAndRejectsWrongSizes) {
  Env env("drawer");
  env.reset(4);
  for (int k = 0; k < 3; ++k) env.step({0.2f, -0.1f, 0, 0, 0, 0.3f, 1});
  std::vector<float> s = env.state();
  EXPECT_EQ(static_cast<int64_t>(s.size()), env.state_dim());
  Env other("drawer");
  other.set_state(s);
  EXPECT_EQ(other.state(), s);
  env.set_state(s);  // both now hold the same float32-rounded state
  EXPECT_EQ(other.observe(), env.observe());
  s.pop_back();
  EXPECT_THROW(other.set_state(s), Error);
}

TEST(EnvTest, EnvArgsDescribeTheEnvironment) {
  EnvConfig config;
  config.fs = 16.7;
  Env env("stack3", config);
  nlohmann::json args = env.env_args();
  EXPECT_EQ(args["env_name"], "stack3");
  EXPECT_EQ(args["type"], 2);  // robomimic's EnvType::GYM_TYPE
  EXPECT_EQ(args["simulator"], "trajcat.sim");
  EXPECT_DOUBLE_EQ(args["env_kwargs"]["control_freq"].get<double>(), 16.7);
  EXPECT_EQ(args["env_kwargs"]["substeps"], 30);
  EXPECT_DOUBLE_EQ(args["env_kwargs"]["physics_timestep"].get<double>(), 0.002);
  const nlohmann::json& controller = args["env_kwargs"]["controller_configs"];
  EXPECT_TRUE(controller["control_delta"].get<bool>());
  EXPECT_DOUBLE_EQ(controller["reference_rate"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(controller["max_linear_speed"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(controller["max_step_linear"].get<double>(), 0.05);  // d_max = v_max / f_ref
  EXPECT_DOUBLE_EQ(controller["max_step_angular"].get<double>(), 0.15);
}

TEST(EnvTest, UnknownTaskAndBadRateAreErrors) {
  try {
    Env env("juggle");
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown task 'juggle'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("peg-insert"), std::string::npos);  // lists the names
  }
  EnvConfig config;
  config.fs = -1;
  EXPECT_THROW(Env("lift", config), Error);
}

}  // namespace
}  // namespace trajcat::sim
