// Expert for peg-insert: grasp the peg near its top, carry it above the hole with the peg's
// heading matched to the hole's (modulo 90°), hover, re-centre the peg's bottom over the hole
// from a fresh look (the small correction), insert slowly, let go. A jammed insertion is backed
// out and retried.

#include <cmath>

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

constexpr double kPegHalfLength = 0.04;
constexpr double kDepth = 0.05;  // fixture height (m)

class PegInsertExpert final : public ScriptedExpert {
 public:
  using ScriptedExpert::ScriptedExpert;

 protected:
  void restart() override {
    phase_ = Phase::kGrasp;
    attempts_ = 0;
  }

  void plan(const Observation& obs) override {
    const Vec3 peg = vec3(obs, "peg_pos");
    const Quat peg_q = quat(obs, "peg_quat");
    const Vec3 eef = vec3(obs, "eef_pos");
    const double eef_yaw = yaw_of(quat(obs, "eef_quat"));
    const Vec3 hole = {scalar(obs, "goal", 0), scalar(obs, "goal", 1), scalar(obs, "goal", 2)};
    const double hole_yaw = scalar(obs, "goal", 3);
    const Vec3 bottom = peg_bottom(peg, peg_q);
    // Where the gripper must go so that the peg's bottom lands on `target`, keeping the grasp.
    auto gripper_for = [&](const Vec3& target) {
      return Vec3{target[0] + eef[0] - bottom[0], target[1] + eef[1] - bottom[1],
                  target[2] + eef[2] - bottom[2]};
    };
    const double in_hand = [&] {
      double r = wrap_angle(box_yaw(peg_q) - eef_yaw);
      return r - std::round(r / (M_PI / 2)) * (M_PI / 2);
    }();
    const double insert_yaw = closest_yaw(hole_yaw - in_hand, eef_yaw, M_PI / 2);
    switch (phase_) {
      case Phase::kGrasp:
        queue_grasp(obs, peg, box_yaw(peg_q), {hole}, kPegHalfLength - 0.022);
        phase_ = Phase::kCarry;
        break;
      case Phase::kCarry: {
        if (!held(peg, eef)) {
          retry();
          break;
        }
        // Lift until the peg's bottom clears the rim by 5-8 cm, then carry it over the hole (the
        // grasp offset is measured again once hovering).
        const Vec3 over = gripper_for({hole[0], hole[1], kDepth + sample(0.05, 0.08)});
        move({eef[0], eef[1], over[2]}, eef_yaw, transit_speed(), 0.01);
        move(jitter(over, 0.004, 0.004), insert_yaw, transit_speed(), 0.006);
        maybe_pause(0.3);
        phase_ = Phase::kAlign;
        break;
      }
      case Phase::kAlign: {
        if (!held(peg, eef)) {
          retry();
          break;
        }
        // Fresh look: put the peg's bottom 8 mm above the rim, centred on the hole.
        move(gripper_for({hole[0], hole[1], kDepth + 0.008}), insert_yaw, approach_speed(), 0.0015,
             1.0);
        wait(sample(0.1, 0.3));
        phase_ = Phase::kInsert;
        break;
      }
      case Phase::kInsert: {
        const double off = std::hypot(bottom[0] - hole[0], bottom[1] - hole[1]);
        if (off > 0.0025 && attempts_ < 6) {  // not centred well enough yet: correct again
          ++attempts_;
          phase_ = Phase::kAlign;
          plan(obs);
          break;
        }
        move(gripper_for({hole[0], hole[1], 0.006}), insert_yaw, sample(0.02, 0.035), 0.003, 0.8);
        phase_ = Phase::kRelease;
        break;
      }
      case Phase::kRelease:
        if (bottom[2] > kDepth - 0.02 && attempts_ < 8) {
          // Jammed at the rim: back out, re-centre, try again.
          ++attempts_;
          move({eef[0], eef[1], eef[2] + 0.02}, eef_yaw, approach_speed(), 0.004);
          phase_ = Phase::kAlign;
          break;
        }
        grip(-1, sample(0.3, 0.5));
        move({eef[0], eef[1], eef[2] + sample(0.06, 0.1)}, eef_yaw, approach_speed() * 1.5, 0.01);
        phase_ = Phase::kDone;
        break;
      case Phase::kDone:
        wait(0.5);
        break;
    }
  }

 private:
  enum class Phase { kGrasp, kCarry, kAlign, kInsert, kRelease, kDone };

  static Vec3 peg_bottom(const Vec3& center, const Quat& q) {
    double m[9];
    mju_quat2Mat(m, q.data());
    return {center[0] - m[2] * kPegHalfLength, center[1] - m[5] * kPegHalfLength,
            center[2] - m[8] * kPegHalfLength};
  }

  static bool held(const Vec3& peg, const Vec3& eef) {
    return std::hypot(peg[0] - eef[0], peg[1] - eef[1]) < 0.03 && eef[2] - peg[2] < 0.06 &&
           eef[2] - peg[2] > -0.02;
  }

  void retry() {
    ++attempts_;
    grip(-1, 0.3);
    phase_ = Phase::kGrasp;
  }

  Phase phase_ = Phase::kGrasp;
  int attempts_ = 0;
};

}  // namespace

std::unique_ptr<Expert> make_peg_insert_expert(double fs, const ControllerConfig& c,
                                               const ExpertConfig& e) {
  return std::make_unique<PegInsertExpert>(fs, c, e);
}

}  // namespace trajcat::sim
