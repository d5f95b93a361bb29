#pragma once
/// The simulation environment: one task, the robot and the delta end-effector controller at a
/// chosen control rate.
///
///   Env env("lift", {.fs = 20});
///   Observation obs = env.reset(seed);
///   StepResult r = env.step(action);   // r.obs, r.reward, r.done, r.info
///
/// Deterministic: the same seed and the same actions give a bit-identical trajectory. The
/// initial state is rounded to float32 before the first step, so the state recorded in a file
/// (float32) restores it exactly (set_state) and replaying the recorded actions reproduces the
/// recorded states.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/sim/controller.h"
#include "trajcat/sim/image.h"
#include "trajcat/sim/mujoco_model.h"
#include "trajcat/sim/renderer.h"
#include "trajcat/sim/task.h"

namespace trajcat::sim {

struct EnvConfig {
  double fs = 20.0;  ///< control rate (Hz)
  ControllerConfig controller;
  double time_limit_s = 0.0;         ///< episode limit; 0 = the task's own
  bool terminate_on_success = true;  ///< done as soon as the success predicate holds
  double joint_init_noise = 0.02;    ///< stddev (rad) of the initial arm posture around home
  /// Cameras camera_images() renders, e.g. {"agentview", "eye_in_hand"} (scene cameras:
  /// docs/sim.md).
  std::vector<std::string> cameras;
  int image_size = 84;  ///< their frames are image_size × image_size RGB (robomimic's default 84)
};

struct StepInfo {
  bool success = false;       ///< success predicate after this step
  bool time_limit = false;    ///< the episode reached its step limit
  int clipped = 0;            ///< action components clipped to [-1, 1] in this step
  int64_t clipped_total = 0;  ///< ... since reset
  /// Arm components clipped to the velocity limit ±speed_limit() = ±min(1, f_ref / fs) in this
  /// step (a per-step displacement faster than v_max or w_max; controller.h).
  int speed_clipped = 0;
  int64_t speed_clipped_total = 0;  ///< ... since reset
  int64_t step = 0;                 ///< steps taken since reset (this one included)
  double time_s = 0.0;              ///< simulated time since reset (s)
};

struct StepResult {
  Observation obs;    ///< after the step
  double reward = 0;  ///< sparse: 1 when the success predicate holds, else 0
  bool done = false;  ///< success (with terminate_on_success) or time limit
  StepInfo info;
};

class Env {
 public:
  /// Throws trajcat::Error for an unknown task or a bad rate/config.
  Env(const std::string& task, EnvConfig config = {});

  /// Randomizes the initial state from `seed` and returns the first observation.
  Observation reset(uint64_t seed);
  /// Applies one action. NaN/Inf → trajcat::Error naming the step and component; components
  /// outside [-1, 1] are clipped and counted in info (clipped), and so are arm components beyond
  /// the velocity limit ±controller().speed_limit() (speed_clipped). Stepping after done is allowed
  /// (the time-limit flag stays set).
  StepResult step(const Action& action);

  /// Flat simulator state [qpos (nq), qvel (nv), act (na), task parameters] as float32, for
  /// files and replay (task parameters: Task::parameters(), e.g. where a fixture stands).
  std::vector<float> state() const;
  int64_t state_dim() const;
  /// Restores a state from state(); throws trajcat::Error on a size mismatch. Resets the
  /// step counter and solver warm start, exactly as reset() leaves them.
  void set_state(const std::vector<float>& state);

  Observation observe() const;
  bool success() const;

  /// Frames of the configured cameras (EnvConfig::cameras) at the current state: camera name →
  /// image_size × image_size RGB, top row first. Empty when no camera is configured. Rendering
  /// is explicit (a step never renders): the first call creates the offscreen renderer (OSMesa),
  /// and the same state renders the same pixels.
  std::map<std::string, Image> camera_images();
  /// Every camera of the scene (agentview, eye_in_hand, perspective, ...), in model order.
  std::vector<std::string> camera_names() const;

  const Task& task() const { return *task_; }
  const EnvConfig& config() const { return config_; }
  const DeltaEeController& controller() const { return *controller_; }
  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }
  double fs() const { return config_.fs; }
  double time_limit_s() const;
  int64_t max_steps() const;  ///< ceil(time_limit_s · fs)
  int64_t steps() const { return step_; }

  /// Everything needed to rebuild this environment: task, rate, timestep, substeps, controller,
  /// limits, cameras (robomimic's env_args shape: env_name, type, env_kwargs; camera_names,
  /// camera_heights, camera_widths as robosuite names them).
  nlohmann::json env_args() const;

 private:
  std::unique_ptr<Task> task_;
  EnvConfig config_;
  ModelPtr model_;
  DataPtr data_;
  std::unique_ptr<DeltaEeController> controller_;
  void check_cameras() const;

  std::unique_ptr<OffscreenRenderer> renderer_;  ///< made by the first camera_images()
  int64_t step_ = 0;
  int64_t clipped_total_ = 0;
  int64_t speed_clipped_total_ = 0;
};

}  // namespace trajcat::sim
