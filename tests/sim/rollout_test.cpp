// Demonstrations through the data layer: a collected file loads with load_dataset at the right
// rate and dimensions, and replaying its actions reproduces the recorded states exactly.

#include "trajcat/sim/rollout.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat::sim {
namespace {

data::Dataset collect(const std::string& task, double fs, int episodes, const std::string& out) {
  EnvConfig config;
  config.fs = fs;
  Env env(task, config);
  auto expert = make_expert(task, fs, config.controller);
  data::Dataset ds;
  for (int i = 0; i < episodes; ++i) {
    Rollout r = record_expert_episode(env, *expert, 100 + i);
    EXPECT_TRUE(r.success);
    r.episode.index = i;
    ds.episodes.push_back(std::move(r.episode));
  }
  data::save_dataset(ds, out);
  return ds;
}

TEST(RolloutTest, CollectedFileLoadsWithRateAndDimensions) {
  testing::ScratchDir dir;
  const std::string path = dir.file("stack.hdf5");
  data::Dataset written = collect("stack", 16.7, 2, path);
  data::Dataset ds = data::load_dataset(path);
  ASSERT_EQ(ds.episodes.size(), 2u);
  EXPECT_EQ(ds.format, "robomimic-hdf5");
  EXPECT_EQ(ds.rates(), std::vector<double>({16.7}));
  EXPECT_EQ(ds.action_dim(), 7);
  Env env("stack");
  for (size_t i = 0; i < ds.episodes.size(); ++i) {
    const data::Episode& e = ds.episodes[i];
    EXPECT_EQ(e.task, "stack");
    EXPECT_EQ(e.num_frames(), written.episodes[i].num_frames());
    EXPECT_EQ(e.actions.values, written.episodes[i].actions.values);
    ASSERT_EQ(e.action_kinds.size(), 7u);
    for (int d = 0; d < 6; ++d) {
      EXPECT_EQ(e.action_kinds[d], data::ActionKind::kDelta);  // per-step displacements
    }
    EXPECT_EQ(e.action_kinds[6], data::ActionKind::kGripper);
    EXPECT_EQ(e.action_names[6], "gripper");
    EXPECT_EQ(e.observations.at("states").cols, env.state_dim());
    EXPECT_EQ(e.observations.at("eef_pos").cols, 3);
    EXPECT_EQ(e.observations.at("cube_a_quat").cols, 4);
    EXPECT_EQ(e.observations.at("rewards").cols, 1);
    EXPECT_EQ(e.observations.at("dones").at(e.num_frames() - 1, 0), 1.0f);
    EXPECT_EQ(e.observations.at("rewards").at(e.num_frames() - 1, 0), 1.0f);  // ends in success
    EXPECT_EQ(e.metadata.at("seed"), std::to_string(100 + i));
    std::string task;
    EnvConfig config = env_config_from_episode(e, &task);
    EXPECT_EQ(task, "stack");
    EXPECT_DOUBLE_EQ(config.fs, 16.7);
    EXPECT_DOUBLE_EQ(config.controller.reference_rate, 10.0);
    EXPECT_EQ(e.metadata.at("speed_clipped_actions"), "0");
  }
}

TEST(RolloutTest, ReplayReproducesRecordedStatesExactly) {
  testing::ScratchDir dir;
  const std::string path = dir.file("push.hdf5");
  collect("push", 25, 2, path);
  data::Dataset ds = data::load_dataset(path);
  std::string task;
  EnvConfig config = env_config_from_episode(ds.episodes[0], &task);
  Env env(task, config);
  for (const data::Episode& e : ds.episodes) {
    ReplayReport r = replay_episode(env, e);
    EXPECT_EQ(r.steps, e.num_frames());
    EXPECT_EQ(r.max_state_error, 0.0) << e.where();
    EXPECT_EQ(r.first_divergent_step, -1) << e.where();
    EXPECT_TRUE(r.success);
    EXPECT_TRUE(r.recorded_success);
  }
}

TEST(RolloutTest, ReplayDetectsATamperedAction) {
  EnvConfig config;
  config.fs = 10;
  Env env("lift", config);
  auto expert = make_expert("lift", 10, config.controller);
  Rollout r = record_expert_episode(env, *expert, 4);
  r.episode.actions.at(5, 0) += 0.5f;
  ReplayReport report = replay_episode(env, r.episode);
  EXPECT_EQ(report.first_divergent_step, 6);
  EXPECT_GT(report.max_state_error, 0.0);
}

TEST(RolloutTest, TheEpisodeRateAndOlderControllerDescriptionsDecide) {
  EnvConfig config;
  config.fs = 10;
  Env env("lift", config);
  auto expert = make_expert("lift", 10, config.controller);
  Rollout r = record_expert_episode(env, *expert, 4);
  std::string task;
  // A resampled episode carries its new rate; env_args still says 10 Hz.
  r.episode.fs = 50;
  EXPECT_DOUBLE_EQ(env_config_from_episode(r.episode, &task).fs, 50.0);
  r.episode.fs = 0;  // no rate of its own: env_args' control_freq
  EXPECT_DOUBLE_EQ(env_config_from_episode(r.episode, &task).fs, 10.0);
  // Before reference_rate existed an action was scaled by v_max / fs, i.e. f_ref = fs.
  nlohmann::json args = nlohmann::json::parse(r.episode.metadata.at("env_args"));
  args["env_kwargs"]["control_freq"] = 25.0;
  args["env_kwargs"]["controller_configs"].erase("reference_rate");
  r.episode.metadata["env_args"] = args.dump();
  EnvConfig old = env_config_from_episode(r.episode, &task);
  EXPECT_DOUBLE_EQ(old.fs, 25.0);
  EXPECT_DOUBLE_EQ(old.controller.reference_rate, 25.0);
}

TEST(RolloutTest, ForeignEpisodesAreRefused) {
  data::Episode e;
  e.actions = data::Array2f(3, 7);
  e.fs = 20;
  e.source = "x.hdf5";
  std::string task;
  EXPECT_THROW(env_config_from_episode(e, &task), Error);
  e.metadata["env_args"] = R"({"env_name": "Lift", "type": 1, "env_kwargs": {}})";
  EXPECT_THROW(env_config_from_episode(e, &task), Error);
  Env env("lift");
  EXPECT_THROW(replay_episode(env, e), Error);  // no states
  e.observations["states"] = data::Array2f(3, 5);
  e.observations["rewards"] = data::Array2f(3, 1);
  EXPECT_THROW(replay_episode(env, e), Error);  // wrong state size
}

}  // namespace
}  // namespace trajcat::sim
