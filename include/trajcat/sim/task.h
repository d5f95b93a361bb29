#pragma once
/// A manipulation task: the objects it adds to the scene, how its initial state is randomized,
/// what it observes, its success predicate and its time limit. Tasks are created by name.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "trajcat/sim/random.h"
#include "trajcat/sim/robot.h"
#include "trajcat/sim/scene_mjcf.h"

namespace trajcat::sim {

/// Named float streams: name → values. Robot streams (every task): eef_pos [3] (m, world),
/// eef_quat [4] (w, x, y, z, world), gripper_opening [1] (m between the pads, 0..0.08),
/// joint_pos [7] (rad), joint_vel [7] (rad/s). Task streams: <object>_pos [3], <object>_quat [4]
/// and goal [k] (documented per task in docs/sim.md).
using Observation = std::map<std::string, std::vector<float>>;

struct TaskInfo {
  std::string name;                    ///< "lift", "stack", ...
  std::string description;             ///< one sentence for `trajcat sim tasks`
  double time_limit_s = 0;             ///< episode limit in seconds of simulated time
  std::string camera = "perspective";  ///< the scene camera that shows the task best
};

class Task {
 public:
  virtual ~Task() = default;

  virtual const TaskInfo& info() const = 0;
  /// MJCF of the task's objects, fixtures and markers.
  virtual SceneObjects scene() const = 0;
  /// Resolves the task's names in the compiled model (called once, before anything else). The
  /// task keeps `model`: episode parameters (below) are written into it.
  virtual void bind(mjModel* model) = 0;
  /// Writes a randomized initial object state into data->qpos (the robot is already placed)
  /// and draws the episode parameters.
  virtual void randomize(mjData* data, Rng& rng) = 0;

  /// Episode parameters that live in the model rather than in qpos: where a static fixture or
  /// a goal marker stands. They are part of the recorded state (after qpos, qvel, act).
  virtual std::vector<double> parameters() const { return {}; }
  /// Restores parameters() output; the size is checked by the caller.
  virtual void set_parameters(const std::vector<double>& values) { (void)values; }
  virtual int num_parameters() const { return 0; }
  /// Adds the task's streams (object poses, goal) to `obs`; `data` is forward-computed.
  virtual void observe(const mjData* data, Observation& obs) const = 0;
  /// Success predicate on a forward-computed state.
  virtual bool success(const mjData* data) const = 0;
};

/// Names of every task, in presentation order.
std::vector<std::string> task_names();
/// Creates a task by name; throws trajcat::Error listing the valid names otherwise.
std::unique_ptr<Task> make_task(const std::string& name);

}  // namespace trajcat::sim
