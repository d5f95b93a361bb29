#include "trajcat/sim/rollout.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

/// Appends one row to a growing [T, k] stream.
void append_row(data::Array2f& stream, const float* values, int64_t k) {
  if (stream.rows == 0) stream.cols = k;
  stream.values.insert(stream.values.end(), values, values + k);
  ++stream.rows;
}

const data::Array2f& require_stream(const data::Episode& episode, const std::string& name) {
  auto it = episode.observations.find(name);
  TRAJCAT_CHECK(it != episode.observations.end(),
                "{}: no '{}' stream; replay needs the states and rewards that `trajcat sim "
                "collect` records",
                episode.where(), name);
  return it->second;
}

/// Appends the current frame of every configured camera to `episode.images` as
/// "<camera>_image" (robomimic's key).
void append_camera_frames(Env& env, data::Episode& episode) {
  for (auto& [camera, image] : env.camera_images()) {
    data::ImageStream& stream = episode.images[camera + "_image"];
    if (stream.frames == 0) {
      stream.height = image.height;
      stream.width = image.width;
      stream.channels = 3;
    }
    stream.pixels.insert(stream.pixels.end(), image.rgb.begin(), image.rgb.end());
    ++stream.frames;
  }
}

}  // namespace

Rollout record_expert_episode(Env& env, Expert& expert, uint64_t seed) {
  Rollout r;
  data::Episode& e = r.episode;
  Observation obs = env.reset(seed);
  expert.reset(seed);
  data::Array2f& states = e.observations["states"];
  data::Array2f& rewards = e.observations["rewards"];
  data::Array2f& dones = e.observations["dones"];
  StepResult step;
  do {
    for (const auto& [name, values] : obs) {
      append_row(e.observations[name], values.data(), static_cast<int64_t>(values.size()));
    }
    std::vector<float> state = env.state();
    append_row(states, state.data(), static_cast<int64_t>(state.size()));
    append_camera_frames(env, e);
    const Action action = expert.act(obs);
    append_row(e.actions, action.data(), kActionDim);
    step = env.step(action);
    const float reward = static_cast<float>(step.reward);
    const float done = step.done ? 1.0f : 0.0f;
    append_row(rewards, &reward, 1);
    append_row(dones, &done, 1);
    obs = std::move(step.obs);
  } while (!step.done);

  r.success = step.info.success;
  r.duration_s = step.info.time_s;
  r.clipped = step.info.clipped_total;
  r.speed_clipped = step.info.speed_clipped_total;
  e.fs = env.fs();
  e.task = env.task().info().name;
  // The arm components are per-step displacements (in units of d_max, controller.h): the same
  // motion at a higher rate has proportionally smaller values, which is the data layer's
  // "delta" rule (resampling integrates and re-differences them).
  e.action_kinds.assign(6, data::ActionKind::kDelta);
  e.action_kinds.push_back(data::ActionKind::kGripper);
  e.action_names.assign(kActionNames.begin(), kActionNames.end());
  e.metadata["env_args"] = env.env_args().dump();
  e.metadata["seed"] = std::to_string(seed);
  e.metadata["success"] = r.success ? "true" : "false";
  e.metadata["duration_s"] = fmt::format("{}", r.duration_s);
  e.metadata["clipped_actions"] = std::to_string(r.clipped);
  e.metadata["speed_clipped_actions"] = std::to_string(r.speed_clipped);
  return r;
}

Rollout run_expert_episode(Env& env, Expert& expert, uint64_t seed) {
  Rollout r;
  Observation obs = env.reset(seed);
  expert.reset(seed);
  StepResult step;
  do {
    step = env.step(expert.act(obs));
    obs = std::move(step.obs);
  } while (!step.done);
  r.success = step.info.success;
  r.duration_s = step.info.time_s;
  r.clipped = step.info.clipped_total;
  r.speed_clipped = step.info.speed_clipped_total;
  return r;
}

ReplayReport replay_episode(Env& env, const data::Episode& episode) {
  const data::Array2f& states = require_stream(episode, "states");
  const data::Array2f& rewards = require_stream(episode, "rewards");
  TRAJCAT_CHECK(states.cols == env.state_dim(),
                "{}: states have {} values per step but task '{}' has {} (qpos + qvel + act + "
                "task parameters)",
                episode.where(), states.cols, env.task().info().name, env.state_dim());
  TRAJCAT_CHECK(episode.action_dim() == kActionDim, "{}: actions have {} dimensions, expected {}",
                episode.where(), episode.action_dim(), kActionDim);
  ReplayReport report;
  report.steps = episode.num_frames();
  report.recorded_success = rewards.at(rewards.rows - 1, 0) > 0;
  env.set_state(std::vector<float>(states.row(0), states.row(0) + states.cols));
  StepResult step;
  for (int64_t t = 0; t < episode.num_frames(); ++t) {
    std::vector<float> now = env.state();
    double err = 0;
    for (int64_t i = 0; i < states.cols; ++i) {
      err = std::max(err, static_cast<double>(std::fabs(now[i] - states.at(t, i))));
    }
    report.max_state_error = std::max(report.max_state_error, err);
    if (err > 0 && report.first_divergent_step < 0) report.first_divergent_step = t;
    Action a;
    for (int i = 0; i < kActionDim; ++i) a[i] = episode.actions.at(t, i);
    step = env.step(a);
  }
  report.success = step.info.success;
  return report;
}

EnvConfig env_config_from_episode(const data::Episode& episode, std::string* task) {
  auto it = episode.metadata.find("env_args");
  TRAJCAT_CHECK(it != episode.metadata.end(),
                "{}: no env_args metadata: not recorded by `trajcat sim collect`", episode.where());
  nlohmann::json args = nlohmann::json::parse(it->second, nullptr, /*allow_exceptions=*/false);
  // "simulator" since issue 15; before it, "type" held the name (files of earlier versions).
  const bool ours =
      args.is_object() && (args.value("simulator", nlohmann::json()) == "trajcat.sim" ||
                           args.value("type", nlohmann::json()) == "trajcat.sim");
  TRAJCAT_CHECK(ours && args.contains("env_name") && args["env_name"].is_string() &&
                    args.value("env_kwargs", nlohmann::json()).is_object(),
                "{}: env_args is not a trajcat.sim environment description: {}", episode.where(),
                it->second.substr(0, 200));
  const nlohmann::json& kw = args["env_kwargs"];
  EnvConfig config;
  *task = args["env_name"].get<std::string>();
  // The episode's own rate decides: after `trajcat resample` it differs from the recorded
  // control_freq, and the resampled delta actions are meant for the new rate.
  const bool own_rate = std::isfinite(episode.fs) && episode.fs > 0;
  config.fs = own_rate ? episode.fs : kw.value("control_freq", 0.0);
  config.time_limit_s = kw.value("time_limit_s", 0.0);
  config.terminate_on_success = kw.value("terminate_on_success", true);
  config.joint_init_noise = kw.value("joint_init_noise", config.joint_init_noise);
  if (kw.contains("camera_names") && kw["camera_names"].is_array()) {
    for (const auto& name : kw["camera_names"]) {
      if (name.is_string()) config.cameras.push_back(name.get<std::string>());
    }
    config.image_size = kw.value("camera_heights", config.image_size);
  }
  if (kw.contains("controller_configs")) {
    const nlohmann::json& controller = kw["controller_configs"];
    TRAJCAT_CHECK(controller.is_object(), "{}: env_args controller_configs is not an object",
                  episode.where());
    config.controller = controller;
    // Files written before reference_rate existed scaled an action by v_max / fs (a velocity
    // fraction), which is f_ref = fs.
    if (!controller.contains("reference_rate")) config.controller.reference_rate = config.fs;
  }
  return config;
}

}  // namespace trajcat::sim
