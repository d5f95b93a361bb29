// lift: pick a 4 cm cube up from a random place on the table and raise it 8 cm.

#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"

namespace trajcat::sim {
namespace {

constexpr double kHalf = 0.02;        // cube half size (m)
constexpr double kLiftHeight = 0.10;  // success: cube centre at least this high (m)

class LiftTask final : public Task {
 public:
  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    SceneObjects s;
    s.worldbody = fmt::format(R"(
    <body name="cube" pos="0 0 {h}">
      <freejoint/>
      <geom name="cube" class="object" type="box" size="{h} {h} {h}" material="red"/>
    </body>)",
                              fmt::arg("h", kHalf));
    return s;
  }

  void bind(mjModel* model) override { cube_ = bind_free_body(model, "cube"); }

  void randomize(mjData* data, Rng& rng) override {
    place(data, cube_, {rng.uniform(-0.1, 0.1), rng.uniform(-0.15, 0.15), kHalf},
          rng.uniform(-M_PI / 4, M_PI / 4));
  }

  void observe(const mjData* data, Observation& obs) const override {
    add_pose_streams(obs, data, cube_);
    Vec3 p = position_of(data, cube_);
    obs["goal"] = {static_cast<float>(p[0]), static_cast<float>(p[1]),
                   static_cast<float>(kLiftHeight)};
  }

  bool success(const mjData* data) const override {
    return position_of(data, cube_)[2] >= kLiftHeight;
  }

 private:
  TaskInfo info_{"lift", "pick up a 4 cm cube from a random pose and raise it 8 cm", 10.0};
  FreeBody cube_;
};

}  // namespace

std::unique_ptr<Task> make_lift_task() { return std::make_unique<LiftTask>(); }

}  // namespace trajcat::sim
