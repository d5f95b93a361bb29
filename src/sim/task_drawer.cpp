// drawer: open a drawer by its handle, put a 4 cm cube into it, close it again. The cabinet's
// position is an episode parameter; the cube starts beside the cabinet at a random pose.
//
// Cabinet frame (x away from the robot): front face at x = -0.11, the drawer slides out toward
// -x (joint "drawer", 0 = closed, up to 0.15 m). The handle is a block on the drawer's front
// panel, 3 cm wide across y, grasped with the fingers closing along y.

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {
namespace {

constexpr double kCubeHalf = 0.02;
// Drawer interior in the drawer's frame (equal to the cabinet frame when closed).
constexpr double kInteriorX0 = -0.1, kInteriorX1 = 0.085, kInteriorHalfY = 0.085;
constexpr double kInteriorFloor = 0.02, kWallTop = 0.09;
constexpr double kHandleX = -0.14, kHandleZ = 0.055;  // grasp point on the handle
constexpr double kClosed = 0.012;                     // success: opening below this (m)

class DrawerTask final : public Task {
 public:
  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    SceneObjects s;
    s.worldbody =
        fmt::format(R"(
    <body name="cube" pos="-0.1 0 {h}">
      <freejoint/>
      <geom name="cube" class="object" type="box" size="{h} {h} {h}" material="red"/>
    </body>
    <body name="cabinet" pos="0.14 0 0">
      <geom class="fixture" size="0.11 0.11 0.005" pos="0 0 0.005" material="wood"/>
      <geom class="fixture" size="0.11 0.11 0.005" pos="0 0 0.125" material="wood"/>
      <geom class="fixture" size="0.11 0.005 0.055" pos="0 0.105 0.065" material="wood"/>
      <geom class="fixture" size="0.11 0.005 0.055" pos="0 -0.105 0.065" material="wood"/>
      <geom class="fixture" size="0.005 0.1 0.055" pos="0.105 0 0.065" material="wood"/>
      <body name="drawer" pos="0 0 0">
        <joint name="drawer" type="slide" axis="-1 0 0" range="0 0.15" damping="6"
               frictionloss="0.4" armature="0.2"/>
        <geom class="fixture" size="0.0475 0.0475 0.005" pos="-0.0525 -0.0475 0.015" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.0475 0.0475 0.005" pos="-0.0525 0.0475 0.015" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.0475 0.0475 0.005" pos="0.0425 -0.0475 0.015" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.0475 0.0475 0.005" pos="0.0425 0.0475 0.015" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.095 0.005 0.035" pos="-0.005 0.09 0.055" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.095 0.005 0.035" pos="-0.005 -0.09 0.055" mass="0.06"
              material="metal"/>
        <geom class="fixture" size="0.005 0.085 0.035" pos="0.09 0 0.055" mass="0.05"
              material="metal"/>
        <geom name="drawer_front" class="fixture" size="0.005 0.1 0.05" pos="-0.105 0 0.06"
              mass="0.1" material="wood"/>
        <geom name="handle" class="fixture" size="0.025 0.015 0.02" pos="-0.135 0 0.055"
              mass="0.03" material="robot_dark" friction="1.2 0.01 0.001"/>
        <site name="handle" pos="{hx} 0 {hz}" size="0.004" group="3"/>
      </body>
    </body>)",
                    fmt::arg("h", kCubeHalf), fmt::arg("hx", kHandleX), fmt::arg("hz", kHandleZ));
    s.contact = R"(
    <exclude body1="cabinet" body2="drawer"/>)";
    return s;
  }

  void bind(mjModel* model) override {
    model_ = model;
    cube_ = bind_free_body(model, "cube");
    cabinet_ = require_id(model, mjOBJ_BODY, "cabinet");
    int joint = require_id(model, mjOBJ_JOINT, "drawer");
    drawer_qpos_ = model->jnt_qposadr[joint];
    handle_site_ = require_id(model, mjOBJ_SITE, "handle");
  }

  void randomize(mjData* data, Rng& rng) override {
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const double cy = side * rng.uniform(0.05, 0.11);
    set_parameters({rng.uniform(0.12, 0.16), cy});
    place(data, cube_, {rng.uniform(-0.12, 0.04), cy - side * rng.uniform(0.18, 0.22), kCubeHalf},
          rng.uniform(-M_PI / 4, M_PI / 4));
    data->qpos[drawer_qpos_] = 0.0;
  }

  int num_parameters() const override { return 2; }
  std::vector<double> parameters() const override { return body_xy(model_, cabinet_); }
  void set_parameters(const std::vector<double>& values) override {
    set_body_xy(model_, cabinet_, values, "drawer");
  }

  void observe(const mjData* data, Observation& obs) const override {
    add_pose_streams(obs, data, cube_);
    const double opening = data->qpos[drawer_qpos_];
    obs["drawer_opening"] = {static_cast<float>(opening)};
    const double* h = data->site_xpos + 3 * handle_site_;
    obs["handle_pos"] = {static_cast<float>(h[0]), static_cast<float>(h[1]),
                         static_cast<float>(h[2])};
    // goal: centre of the drawer's floor (cube resting there), at the current opening.
    const double cx = model_->body_pos[3 * cabinet_] - opening;
    const double cy = model_->body_pos[3 * cabinet_ + 1];
    obs["goal"] = {static_cast<float>(cx + 0.5 * (kInteriorX0 + kInteriorX1)),
                   static_cast<float>(cy), static_cast<float>(kInteriorFloor + kCubeHalf)};
  }

  bool success(const mjData* data) const override {
    const double opening = data->qpos[drawer_qpos_];
    const Vec3 p = position_of(data, cube_);
    // Cube centre in the drawer frame.
    const double x = p[0] - (model_->body_pos[3 * cabinet_] - opening);
    const double y = p[1] - model_->body_pos[3 * cabinet_ + 1];
    const double margin = 0.75 * kCubeHalf;
    const bool inside = x > kInteriorX0 + margin && x < kInteriorX1 - margin &&
                        std::fabs(y) < kInteriorHalfY - margin && p[2] > kInteriorFloor &&
                        p[2] < kWallTop;
    return inside && opening < kClosed;
  }

 private:
  TaskInfo info_{"drawer",
                 "open a drawer by its handle, put the red cube into it, close the drawer", 40.0,
                 "shoulderview"};
  mjModel* model_ = nullptr;
  FreeBody cube_;
  int cabinet_ = -1;
  int drawer_qpos_ = -1;
  int handle_site_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_drawer_task() { return std::make_unique<DrawerTask>(); }

}  // namespace trajcat::sim
