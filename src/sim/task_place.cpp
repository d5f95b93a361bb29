// place: pick up a 4 cm cube and set it down inside a target circle 15-25 cm away, then let
// go (pick, carry, release: lift's grasp with a placement at a goal read from the
// observation). The target's position is an episode parameter (a marker, no collision).

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {
namespace {

constexpr double kHalf = 0.02;     // cube half size (m)
constexpr double kRadius = 0.035;  // success: cube centre within this of the target centre (m)

class PlaceTask final : public Task {
 public:
  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    SceneObjects s;
    s.worldbody = fmt::format(R"(
    <body name="cube" pos="0 0 {h}">
      <freejoint/>
      <geom name="cube" class="object" type="box" size="{h} {h} {h}" material="red"/>
    </body>
    <body name="target" pos="0.1 0 0">
      <geom name="target" class="marker" type="cylinder" size="{r} 0.0005" pos="0 0 0.0005"/>
      <geom class="marker" type="cylinder" size="0.004 0.001" pos="0 0 0.001" rgba="0.1 0.5 0.2 1"/>
    </body>)",
                              fmt::arg("h", kHalf), fmt::arg("r", kRadius));
    return s;
  }

  void bind(mjModel* model) override {
    model_ = model;
    robot_ = RobotIndex(model);
    cube_ = bind_free_body(model, "cube");
    target_ = require_id(model, mjOBJ_BODY, "target");
  }

  void randomize(mjData* data, Rng& rng) override {
    // Cube and target both in the region the arm reaches comfortably, 15-25 cm apart.
    for (int attempt = 0;; ++attempt) {
      Vec3 c = {rng.uniform(-0.1, 0.1), rng.uniform(-0.15, 0.15), kHalf};
      double angle = rng.uniform(-M_PI, M_PI);
      double distance = rng.uniform(0.15, 0.25);
      Vec3 t = {c[0] + distance * std::cos(angle), c[1] + distance * std::sin(angle), 0.0};
      if ((std::fabs(t[0]) < 0.14 && std::fabs(t[1]) < 0.2) || attempt > 100) {
        place(data, cube_, c, rng.uniform(-M_PI / 4, M_PI / 4));
        set_parameters({t[0], t[1]});
        return;
      }
    }
  }

  int num_parameters() const override { return 2; }
  std::vector<double> parameters() const override { return body_xy(model_, target_); }
  void set_parameters(const std::vector<double>& values) override {
    set_body_xy(model_, target_, values, "place");
  }

  void observe(const mjData* data, Observation& obs) const override {
    add_pose_streams(obs, data, cube_);
    // goal: where the cube's centre belongs.
    obs["goal"] = {static_cast<float>(model_->body_pos[3 * target_]),
                   static_cast<float>(model_->body_pos[3 * target_ + 1]),
                   static_cast<float>(kHalf)};
  }

  bool success(const mjData* data) const override {
    Vec3 p = position_of(data, cube_);
    const double dx = p[0] - model_->body_pos[3 * target_];
    const double dy = p[1] - model_->body_pos[3 * target_ + 1];
    return std::hypot(dx, dy) < kRadius && p[2] < kHalf + 0.005 &&
           !gripper_touches(model_, data, robot_, cube_.body);
  }

 private:
  TaskInfo info_{"place",
                 "pick up a 4 cm cube and set it down in a 7 cm target circle 15-25 cm away", 16.0};
  mjModel* model_ = nullptr;
  RobotIndex robot_;
  FreeBody cube_;
  int target_ = -1;
};

}  // namespace

std::unique_ptr<Task> make_place_task() { return std::make_unique<PlaceTask>(); }

}  // namespace trajcat::sim
