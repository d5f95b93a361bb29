// peg-insert: pick up a square peg (3 cm, 8 cm tall) and insert it into the square hole of a
// fixture (3.4 cm: 4 mm total clearance, 5 cm deep). The fixture's position and heading are
// episode parameters; the peg starts upright at a random pose.

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"
#include "trajcat/core/error.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {
namespace {

constexpr double kPegHalf = 0.015;       // peg half width (m)
constexpr double kPegHalfLength = 0.04;  // peg half length (m)
constexpr double kHoleHalf = 0.017;      // hole half width: clearance 2 · (17 - 15) mm = 4 mm
constexpr double kDepth = 0.05;          // fixture height = hole depth (m)
constexpr double kOuterHalf = 0.06;      // fixture half width (m)
constexpr double kInserted = 0.03;       // success: peg bottom at least this far below the rim

class PegInsertTask final : public Task {
 public:
  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    // Four walls around the hole; each wall is split in two so that no box is much larger than
    // the peg (see the box-box note in scene_mjcf.cpp).
    const double wall = kOuterHalf - kHoleHalf;  // wall thickness
    const double mid = kHoleHalf + wall / 2;     // wall centre offset
    std::string walls;
    int n = 0;
    auto add = [&](double x, double y, double hx, double hy) {
      walls += fmt::format(
          R"(
      <geom name="fixture_{}" class="fixture" size="{} {} {}" pos="{} {} {}" material="wood"
            friction="0.3 0.01 0.001"/>)",
          n++, hx, hy, kDepth / 2, x, y, kDepth / 2);
    };
    // ±x walls span the full width in y (two pieces each); ±y walls fill the gap in x.
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) add(sx * mid, sy * kOuterHalf / 2, wall / 2, kOuterHalf / 2);
    }
    for (double sy : {-1.0, 1.0}) add(0, sy * mid, kHoleHalf, wall / 2);
    SceneObjects s;
    s.worldbody = fmt::format(R"(
    <body name="peg" pos="0 0 {pl}">
      <freejoint/>
      <geom name="peg" class="object" type="box" size="{p} {p} {pl}" material="red"
            friction="0.3 0.01 0.001"/>
    </body>
    <body name="fixture" pos="0.1 0 0">{walls}
      <site name="hole" pos="0 0 {d}" size="0.004" rgba="0.1 0.8 0.3 1" group="2"/>
    </body>)",
                              fmt::arg("p", kPegHalf), fmt::arg("pl", kPegHalfLength),
                              fmt::arg("walls", walls), fmt::arg("d", kDepth));
    return s;
  }

  void bind(mjModel* model) override {
    model_ = model;
    peg_ = bind_free_body(model, "peg");
    fixture_ = require_id(model, mjOBJ_BODY, "fixture");
  }

  void randomize(mjData* data, Rng& rng) override {
    std::vector<Vec3> xy = sample_separated(rng, 2, -0.1, 0.1, -0.17, 0.17, 0.17);
    place(data, peg_, {xy[0][0], xy[0][1], kPegHalfLength}, rng.uniform(-M_PI / 4, M_PI / 4));
    set_parameters({xy[1][0], xy[1][1], rng.uniform(-M_PI / 4, M_PI / 4)});
  }

  int num_parameters() const override { return 3; }
  std::vector<double> parameters() const override {
    return {model_->body_pos[3 * fixture_], model_->body_pos[3 * fixture_ + 1], yaw_};
  }
  void set_parameters(const std::vector<double>& values) override {
    TRAJCAT_CHECK(values.size() == 3, "peg-insert: expected 3 task parameters, got {}",
                  values.size());
    model_->body_pos[3 * fixture_] = values[0];
    model_->body_pos[3 * fixture_ + 1] = values[1];
    yaw_ = values[2];
    Quat q = quat_from_yaw(yaw_);
    for (int i = 0; i < 4; ++i) model_->body_quat[4 * fixture_ + i] = q[i];
  }

  void observe(const mjData* data, Observation& obs) const override {
    add_pose_streams(obs, data, peg_);
    obs["goal"] = {static_cast<float>(model_->body_pos[3 * fixture_]),
                   static_cast<float>(model_->body_pos[3 * fixture_ + 1]),
                   static_cast<float>(kDepth), static_cast<float>(yaw_)};
  }

  bool success(const mjData* data) const override {
    Vec3 p = position_of(data, peg_);
    double m[9];
    Quat q = orientation_of(data, peg_);
    mju_quat2Mat(m, q.data());
    // Bottom face centre: centre minus half the length along the peg's long (z) axis.
    const Vec3 bottom = {p[0] - m[2] * kPegHalfLength, p[1] - m[5] * kPegHalfLength,
                         p[2] - m[8] * kPegHalfLength};
    const double dx = bottom[0] - model_->body_pos[3 * fixture_];
    const double dy = bottom[1] - model_->body_pos[3 * fixture_ + 1];
    return std::hypot(dx, dy) < kHoleHalf && bottom[2] < kDepth - kInserted;
  }

 private:
  TaskInfo info_{"peg-insert",
                 "insert a 3 cm square peg into a 3.4 cm square hole (4 mm clearance), 5 cm "
                 "deep, in a fixture at a random pose",
                 20.0};
  mjModel* model_ = nullptr;
  FreeBody peg_;
  int fixture_ = -1;
  double yaw_ = 0;
};

}  // namespace

std::unique_ptr<Task> make_peg_insert_task() { return std::make_unique<PegInsertTask>(); }

}  // namespace trajcat::sim
