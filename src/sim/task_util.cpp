#include "sim/task_util.h"

#include <algorithm>
#include <cmath>

#include "trajcat/core/error.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {

FreeBody bind_free_body(const mjModel* model, const std::string& name) {
  FreeBody fb;
  fb.name = name;
  fb.body = require_id(model, mjOBJ_BODY, name);
  int joint = model->body_jntadr[fb.body];
  TRAJCAT_CHECK(joint >= 0 && model->jnt_type[joint] == mjJNT_FREE,
                "body '{}' should have a free joint (it is a movable object)", name);
  fb.qpos = model->jnt_qposadr[joint];
  fb.dof = model->jnt_dofadr[joint];
  return fb;
}

void place(mjData* data, const FreeBody& body, const Vec3& pos, double yaw) {
  Quat q = quat_from_yaw(yaw);
  for (int i = 0; i < 3; ++i) data->qpos[body.qpos + i] = pos[i];
  for (int i = 0; i < 4; ++i) data->qpos[body.qpos + 3 + i] = q[i];
  for (int i = 0; i < 6; ++i) data->qvel[body.dof + i] = 0.0;
}

std::vector<double> body_xy(const mjModel* model, int body) {
  return {model->body_pos[3 * body], model->body_pos[3 * body + 1]};
}

void set_body_xy(mjModel* model, int body, const std::vector<double>& values,
                 const std::string& task) {
  TRAJCAT_CHECK(values.size() == 2, "{}: expected 2 task parameters, got {}", task, values.size());
  model->body_pos[3 * body] = values[0];
  model->body_pos[3 * body + 1] = values[1];
}

Vec3 position_of(const mjData* data, const FreeBody& body) {
  const double* p = data->qpos + body.qpos;
  return {p[0], p[1], p[2]};
}

Quat orientation_of(const mjData* data, const FreeBody& body) {
  const double* q = data->qpos + body.qpos + 3;
  double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

void add_pose_streams(Observation& obs, const mjData* data, const FreeBody& body) {
  Vec3 p = position_of(data, body);
  Quat q = orientation_of(data, body);
  obs[body.name + "_pos"] = {static_cast<float>(p[0]), static_cast<float>(p[1]),
                             static_cast<float>(p[2])};
  obs[body.name + "_quat"] = {static_cast<float>(q[0]), static_cast<float>(q[1]),
                              static_cast<float>(q[2]), static_cast<float>(q[3])};
}

bool bodies_touch(const mjModel* model, const mjData* data, int a, int b) {
  for (int i = 0; i < data->ncon; ++i) {
    int b1 = model->geom_bodyid[data->contact[i].geom1];
    int b2 = model->geom_bodyid[data->contact[i].geom2];
    if ((b1 == a && b2 == b) || (b1 == b && b2 == a)) return true;
  }
  return false;
}

bool gripper_touches(const mjModel* model, const mjData* data, const RobotIndex& robot, int body) {
  return bodies_touch(model, data, robot.hand_body, body) ||
         bodies_touch(model, data, robot.finger_body[0], body) ||
         bodies_touch(model, data, robot.finger_body[1], body);
}

std::vector<Vec3> sample_separated(Rng& rng, int count, double x0, double x1, double y0, double y1,
                                   double min_distance) {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    std::vector<Vec3> points;
    for (int tries = 0; tries < 200 && static_cast<int>(points.size()) < count; ++tries) {
      Vec3 p = {rng.uniform(x0, x1), rng.uniform(y0, y1), 0.0};
      bool ok = true;
      for (const Vec3& q : points) {
        if (std::hypot(p[0] - q[0], p[1] - q[1]) < min_distance) ok = false;
      }
      if (ok) points.push_back(p);
    }
    if (static_cast<int>(points.size()) == count) return points;
  }
  fail("cannot place {} objects {} m apart in [{}, {}] x [{}, {}]", count, min_distance, x0, x1, y0,
       y1);
}

}  // namespace trajcat::sim
