// push: push a 9 cm square block, too wide for the 8 cm gripper to grasp, into a target
// circle on the table. The target's position is an episode parameter (a marker, no collision).

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {
namespace {

constexpr double kHalf = 0.045;       // block half width (m)
constexpr double kHalfHeight = 0.02;  // block half height (m)
constexpr double kRadius = 0.03;      // success: block centre within this of the target centre

class PushTask final : public Task {
 public:
  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    SceneObjects s;
    s.worldbody =
        fmt::format(R"(
    <body name="block" pos="0 0 {hz}">
      <freejoint/>
      <geom name="block" class="object" type="box" size="{h} {h} {hz}" material="blue"
            density="500"/>
    </body>
    <body name="target" pos="0.1 0 0">
      <geom name="target" class="marker" type="cylinder" size="{r} 0.0005" pos="0 0 0.0005"/>
      <geom class="marker" type="cylinder" size="0.004 0.001" pos="0 0 0.001" rgba="0.1 0.5 0.2 1"/>
    </body>)",
                    fmt::arg("h", kHalf), fmt::arg("hz", kHalfHeight), fmt::arg("r", kRadius));
    return s;
  }

  void bind(mjModel* model) override {
    model_ = model;
    robot_ = RobotIndex(model);
    block_ = bind_free_body(model, "block");
    target_ = require_id(model, mjOBJ_BODY, "target");
  }

  void randomize(mjData* data, Rng& rng) override {
    // Block in the middle band, target 12-20 cm away in a random direction, both on the table
    // region the arm reaches comfortably.
    for (int attempt = 0;; ++attempt) {
      Vec3 b = {rng.uniform(-0.08, 0.08), rng.uniform(-0.12, 0.12), kHalfHeight};
      double angle = rng.uniform(-M_PI, M_PI);
      double distance = rng.uniform(0.12, 0.2);
      Vec3 t = {b[0] + distance * std::cos(angle), b[1] + distance * std::sin(angle), 0.0};
      if ((t[0] > -0.15 && t[0] < 0.15 && std::fabs(t[1]) < 0.2) || attempt > 100) {
        place(data, block_, b, rng.uniform(-M_PI / 4, M_PI / 4));
        set_parameters({t[0], t[1]});
        return;
      }
    }
  }

  int num_parameters() const override { return 2; }
  std::vector<double> parameters() const override { return body_xy(model_, target_); }
  void set_parameters(const std::vector<double>& values) override {
    set_body_xy(model_, target_, values, "push");
  }

  void observe(const mjData* data, Observation& obs) const override {
    add_pose_streams(obs, data, block_);
    obs["goal"] = {static_cast<float>(model_->body_pos[3 * target_]),
                   static_cast<float>(model_->body_pos[3 * target_ + 1]), 0.0f};
  }

  bool success(const mjData* data) const override {
    Vec3 p = position_of(data, block_);
    const double dx = p[0] - model_->body_pos[3 * target_];
    const double dy = p[1] - model_->body_pos[3 * target_ + 1];
    const bool pinched = bodies_touch(model_, data, robot_.finger_body[0], block_.body) &&
                         bodies_touch(model_, data, robot_.finger_body[1], block_.body);
    return std::hypot(dx, dy) < kRadius && p[2] < kHalfHeight + 0.005 && !pinched;
  }

 private:
  TaskInfo info_{"push", "push a 9 cm block (too wide to grasp) 12-20 cm into a 3 cm target circle",
                 20.0};
  mjModel* model_ = nullptr;
  RobotIndex robot_;
  FreeBody block_;
  int target_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_push_task() { return std::make_unique<PushTask>(); }

}  // namespace trajcat::sim
