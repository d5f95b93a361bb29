#pragma once
// Helpers shared by the task implementations: free bodies, poses, contacts, placement.

#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "sim/pose_math.h"
#include "trajcat/sim/random.h"
#include "trajcat/sim/robot.h"
#include "trajcat/sim/task.h"

namespace trajcat::sim {

/// A body with a free joint.
struct FreeBody {
  std::string name;
  int body = -1;
  int qpos = -1;  ///< qpos address of the free joint (pos 3, quat 4)
  int dof = -1;
};

/// Resolves body `name` and its free joint; throws trajcat::Error when either is missing.
FreeBody bind_free_body(const mjModel* model, const std::string& name);

/// Places a free body at `pos` rotated by `yaw` about z, at rest.
void place(mjData* data, const FreeBody& body, const Vec3& pos, double yaw);

/// World position / orientation from qpos (valid without a forward pass).
Vec3 position_of(const mjData* data, const FreeBody& body);
Quat orientation_of(const mjData* data, const FreeBody& body);

/// Adds <name>_pos [3] and <name>_quat [4] streams.
void add_pose_streams(Observation& obs, const mjData* data, const FreeBody& body);

/// A static body's (x, y) in the model (a fixture or marker, which lives in the model rather
/// than in qpos) as a task's two episode parameters.
std::vector<double> body_xy(const mjModel* model, int body);
/// Moves it to values = {x, y}; throws trajcat::Error naming `task` unless there are two.
void set_body_xy(mjModel* model, int body, const std::vector<double>& values,
                 const std::string& task);

/// True when any contact in `data` joins a geom of body `a` and a geom of body `b`.
bool bodies_touch(const mjModel* model, const mjData* data, int a, int b);
/// True when the hand or a finger touches body `body`.
bool gripper_touches(const mjModel* model, const mjData* data, const RobotIndex& robot, int body);

/// `count` points in the box [x0, x1] × [y0, y1], pairwise at least `min_distance` apart
/// (rejection sampling; throws trajcat::Error if the region cannot hold them).
std::vector<Vec3> sample_separated(Rng& rng, int count, double x0, double x1, double y0, double y1,
                                   double min_distance);

}  // namespace trajcat::sim
