// stack / stack3: put the red cube on the green one (stack), or build a three-block tower
// red on green on blue (stack3, long horizon). Blocks start at random separated poses.

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim/task_util.h"
#include "sim/tasks.h"

namespace trajcat::sim {
namespace {

struct BlockSpec {
  const char* name;
  const char* material;
  double half;  // m
};
// Top to bottom: "cube_a" ends on top.
constexpr BlockSpec kBlocks[3] = {
    {"cube_a", "red", 0.02}, {"cube_b", "green", 0.025}, {"cube_c", "blue", 0.03}};

class StackTask final : public Task {
 public:
  explicit StackTask(int blocks) : blocks_(blocks) {
    info_ = blocks == 2
                ? TaskInfo{"stack", "put the red 4 cm cube on the green 5 cm cube and let go", 16.0}
                : TaskInfo{"stack3",
                           "build a tower: green 5 cm cube on the blue 6 cm cube, then the red "
                           "4 cm cube on top (long horizon)",
                           30.0};
  }

  const TaskInfo& info() const override { return info_; }

  SceneObjects scene() const override {
    SceneObjects s;
    for (int i = 0; i < blocks_; ++i) {
      s.worldbody +=
          fmt::format(R"(
    <body name="{name}" pos="{x} 0 {h}">
      <freejoint/>
      <geom name="{name}" class="object" type="box" size="{h} {h} {h}" material="{mat}"/>
    </body>)",
                      fmt::arg("name", kBlocks[i].name), fmt::arg("x", 0.1 * i),
                      fmt::arg("h", kBlocks[i].half), fmt::arg("mat", kBlocks[i].material));
    }
    return s;
  }

  void bind(mjModel* model) override {
    model_ = model;
    robot_ = RobotIndex(model);
    bodies_.clear();
    for (int i = 0; i < blocks_; ++i) bodies_.push_back(bind_free_body(model, kBlocks[i].name));
  }

  void randomize(mjData* data, Rng& rng) override {
    std::vector<Vec3> xy = sample_separated(rng, blocks_, -0.12, 0.12, -0.18, 0.18, 0.11);
    for (int i = 0; i < blocks_; ++i) {
      place(data, bodies_[i], {xy[i][0], xy[i][1], kBlocks[i].half},
            rng.uniform(-M_PI / 4, M_PI / 4));
    }
  }

  void observe(const mjData* data, Observation& obs) const override {
    for (const FreeBody& b : bodies_) add_pose_streams(obs, data, b);
    // goal: where each upper block's centre belongs, bottom pair first.
    std::vector<float>& goal = obs["goal"];
    Vec3 base = position_of(data, bodies_[blocks_ - 1]);
    double z = base[2] + kBlocks[blocks_ - 1].half;
    for (int i = blocks_ - 2; i >= 0; --i) {
      z += kBlocks[i].half;
      goal.insert(goal.end(), {static_cast<float>(base[0]), static_cast<float>(base[1]),
                               static_cast<float>(z)});
      z += kBlocks[i].half;
    }
  }

  bool success(const mjData* data) const override {
    for (int i = 0; i + 1 < blocks_; ++i) {
      if (!rests_on(data, i, i + 1)) return false;
      if (gripper_touches(model_, data, robot_, bodies_[i].body)) return false;
    }
    // The bottom block stands on the table.
    return position_of(data, bodies_[blocks_ - 1])[2] < kBlocks[blocks_ - 1].half + 0.005;
  }

 private:
  /// Block `upper` sits flat on block `lower`: centred over its top face within the face, at
  /// the right height (±5 mm), tilted less than 10° from resting on a face.
  bool rests_on(const mjData* data, int upper, int lower) const {
    Vec3 u = position_of(data, bodies_[upper]);
    Vec3 l = position_of(data, bodies_[lower]);
    double dz = u[2] - l[2] - (kBlocks[upper].half + kBlocks[lower].half);
    return std::hypot(u[0] - l[0], u[1] - l[1]) < kBlocks[lower].half && std::fabs(dz) < 0.005 &&
           box_tilt(orientation_of(data, bodies_[upper])) < 10.0 * M_PI / 180.0;
  }

  int blocks_;
  TaskInfo info_;
  mjModel* model_ = nullptr;
  RobotIndex robot_;
  std::vector<FreeBody> bodies_;
};

}  // namespace

std::unique_ptr<Task> make_stack_task(int blocks) { return std::make_unique<StackTask>(blocks); }

}  // namespace trajcat::sim
