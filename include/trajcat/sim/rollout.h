#pragma once
/// Rollouts: recording expert demonstrations as data::Episode (written by the data layer as
/// robomimic HDF5), and replaying recorded actions to check they reproduce the recorded states.
///
/// A recorded episode of T steps holds, row t being the moment before action t is applied:
///   actions [T, 7] float32 (delta EE actions, controller.h); action kinds delta×6 + gripper:
///     the arm components are per-step displacements (units of d_max), so resampling integrates
///     and re-differences them;
///   observations: every Observation stream [T, k], plus the robomimic top-level streams
///     rewards [T, 1] and dones [T, 1] (after action t) and states [T, S] (Env::state(), before
///     action t: qpos, qvel, act, task parameters);
///   images: with cameras configured (EnvConfig::cameras), "<camera>_image" [T, H, W, 3] uint8,
///     row t rendered from the state before action t;
///   fs, task, metadata: env_args (Env::env_args() JSON), seed, success, duration_s,
///     clipped_actions, speed_clipped_actions.

#include <cstdint>
#include <string>

#include "trajcat/data/episode.h"
#include "trajcat/sim/env.h"
#include "trajcat/sim/expert.h"

namespace trajcat::sim {

struct Rollout {
  data::Episode episode;
  bool success = false;
  double duration_s = 0;      ///< simulated time (s)
  int64_t clipped = 0;        ///< action components clipped to [-1, 1] during the episode
  int64_t speed_clipped = 0;  ///< arm components clipped to the velocity limit (StepInfo)
};

/// Resets `env` and `expert` with `seed` and runs the expert until done (success or the time
/// limit), recording every step.
Rollout record_expert_episode(Env& env, Expert& expert, uint64_t seed);

/// Runs the expert without recording (faster); returns success and duration.
Rollout run_expert_episode(Env& env, Expert& expert, uint64_t seed);

struct ReplayReport {
  int64_t steps = 0;
  double max_state_error = 0;         ///< max |state - recorded state| over all steps and values
  int64_t first_divergent_step = -1;  ///< first step whose state differs at all; -1 if none
  bool success = false;               ///< success predicate after the last replayed action
  bool recorded_success = false;      ///< the episode's own outcome (last reward > 0)
};

/// Restores the episode's first recorded state and re-applies its actions, comparing the state
/// before every action with the recorded one. Throws trajcat::Error naming the episode when it
/// lacks states/rewards or their sizes do not match this environment.
ReplayReport replay_episode(Env& env, const data::Episode& episode);

/// The environment an episode was recorded in, rebuilt from its env_args metadata (task,
/// controller settings, time limit) at the episode's own rate (env_args' control_freq only when
/// the episode has none: a resampled episode replays at its new rate). A controller
/// description without reference_rate (older files: actions scaled by v_max / fs) gets
/// f_ref = fs. Throws trajcat::Error naming the episode when the metadata
/// is missing or not trajcat's.
EnvConfig env_config_from_episode(const data::Episode& episode, std::string* task);

}  // namespace trajcat::sim
