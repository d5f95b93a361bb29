// Expert for lift: hover above the cube, descend, grasp, lift; re-grasp when the cube stays
// behind.

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

class LiftExpert final : public ScriptedExpert {
 public:
  using ScriptedExpert::ScriptedExpert;

 protected:
  void restart() override {
    phase_ = Phase::kGrasp;
    attempts_ = 0;
  }

  void plan(const Observation& obs) override {
    const Vec3 cube = vec3(obs, "cube_pos");
    const Vec3 eef = vec3(obs, "eef_pos");
    switch (phase_) {
      case Phase::kGrasp: {
        const double yaw =
            closest_yaw(yaw_of(quat(obs, "cube_quat")), yaw_of(quat(obs, "eef_quat")), M_PI / 2);
        if (gripper_command() > 0) grip(-1, 0.3);
        move(jitter({cube[0], cube[1], cube[2] + sample(0.07, 0.12)}, 0.005, 0.01), yaw,
             transit_speed(), 0.01);
        maybe_pause();
        move_with_miss(jitter({cube[0], cube[1], cube[2] + 0.004}, 0.0015, 0.001), yaw,
                       approach_speed());
        grip(1, grip_settle());
        phase_ = Phase::kLift;
        break;
      }
      case Phase::kLift:
        move(jitter({eef[0], eef[1], sample(0.17, 0.22)}, 0.01, 0.005), planned_yaw(),
             transit_speed(), 0.01);
        phase_ = Phase::kCheck;
        break;
      case Phase::kCheck:
        if (cube[2] < 0.05 && eef[2] > 0.1 && attempts_ < 3) {
          ++attempts_;  // the cube stayed on the table: open, come back, try again
          grip(-1, 0.3);
          phase_ = Phase::kGrasp;
        } else {
          wait(0.5);
        }
        break;
    }
  }

 private:
  enum class Phase { kGrasp, kLift, kCheck };
  Phase phase_ = Phase::kGrasp;
  int attempts_ = 0;
};

}  // namespace

std::unique_ptr<Expert> make_lift_expert(double fs, const ControllerConfig& c,
                                         const ExpertConfig& e) {
  return std::make_unique<LiftExpert>(fs, c, e);
}

}  // namespace trajcat::sim
