// Expert for place: grasp the cube, lift it, carry it over the target circle, set it down and
// let go; re-grasp when the cube was dropped or landed outside the circle.

#include <cmath>

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

// As in task_place.cpp: the cube's half size and the success radius around the target (m).
constexpr double kHalf = 0.02;
constexpr double kSuccessRadius = 0.035;

class PlaceExpert final : public ScriptedExpert {
 public:
  using ScriptedExpert::ScriptedExpert;

 protected:
  void restart() override { phase_ = Phase::kPick; }

  void plan(const Observation& obs) override {
    const Vec3 cube = vec3(obs, "cube_pos");
    const Vec3 goal = vec3(obs, "goal");
    const Vec3 eef = vec3(obs, "eef_pos");
    const double cube_yaw = box_yaw(quat(obs, "cube_quat"));
    switch (phase_) {
      case Phase::kPick:
        queue_grasp(obs, cube, cube_yaw);
        phase_ = Phase::kLift;
        break;
      case Phase::kLift:
        move({eef[0], eef[1], eef[2] + sample(0.05, 0.08)}, planned_yaw(), approach_speed() * 2,
             0.01);
        phase_ = Phase::kCarry;
        break;
      case Phase::kCarry: {
        if (!lifted_in_hand(eef, cube, kHalf)) {
          retry();
          break;
        }
        queue_place(obs, cube, cube_yaw, goal, cube_yaw, kHalf + sample(0.06, 0.1));
        phase_ = Phase::kCheck;
        break;
      }
      case Phase::kCheck:
        if (std::hypot(cube[0] - goal[0], cube[1] - goal[1]) < kSuccessRadius &&
            cube[2] < kHalf + 0.005) {
          wait(0.5);  // done; the episode ends on success
        } else {
          retry();
        }
        break;
    }
  }

 private:
  enum class Phase { kPick, kLift, kCarry, kCheck };

  void retry() {
    grip(-1, 0.3);
    phase_ = Phase::kPick;
  }

  Phase phase_ = Phase::kPick;
};

}  // namespace

std::unique_ptr<Expert> make_place_expert(double fs, const ControllerConfig& c,
                                          const ExpertConfig& e) {
  return std::make_unique<PlaceExpert>(fs, c, e);
}

}  // namespace trajcat::sim
