// Expert for push: close the gripper, come down behind the block on the line through the
// target, push in strokes of a few centimetres, and after each stroke re-aim: continue when the
// fingers are still behind the block on the new line, otherwise back off, lift and re-approach.

#include <algorithm>
#include <cmath>

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

constexpr double kHalf = 0.045;        // block half width (m), as in task_push.cpp
constexpr double kFingerHalf = 0.011;  // closed fingers' half depth along the gripper x axis
constexpr double kPushZ = 0.032;       // end-effector height while pushing (tips 16 mm up)
constexpr double kDoneDistance = 0.012;

class PushExpert final : public ScriptedExpert {
 public:
  using ScriptedExpert::ScriptedExpert;

 protected:
  void restart() override { phase_ = Phase::kStart; }

  void plan(const Observation& obs) override {
    const Vec3 block = vec3(obs, "block_pos");
    const Vec3 goal = vec3(obs, "goal");
    const Vec3 eef = vec3(obs, "eef_pos");
    const double dx = goal[0] - block[0];
    const double dy = goal[1] - block[1];
    const double remaining = std::hypot(dx, dy);
    const Vec3 d = {dx / std::max(remaining, 1e-9), dy / std::max(remaining, 1e-9), 0.0};
    const double reach = contact_distance(obs, d);
    const double push_yaw =
        closest_yaw(std::atan2(d[1], d[0]), yaw_of(quat(obs, "eef_quat")), M_PI);
    switch (phase_) {
      case Phase::kStart:
        grip(1, sample(0.2, 0.4));
        move({eef[0], eef[1], std::max(eef[2], 0.08)}, yaw_of(quat(obs, "eef_quat")),
             transit_speed(), 0.01);
        phase_ = Phase::kAim;
        break;
      case Phase::kAim: {
        if (remaining < kDoneDistance) {
          wait(0.5);
          break;
        }
        const double back = reach + sample(0.02, 0.035);
        const Vec3 pre =
            jitter({block[0] - d[0] * back, block[1] - d[1] * back, kPushZ}, 0.002, 0.0);
        move({pre[0], pre[1], sample(0.06, 0.09)}, push_yaw, transit_speed(), 0.008);
        maybe_pause(0.2);
        move({pre[0], pre[1], kPushZ + 0.002 * rng().normal() * variable()}, push_yaw,
             approach_speed(), 0.004);
        phase_ = Phase::kPush;
        break;
      }
      case Phase::kPush: {
        // The fingers end the stroke `stroke` metres further along the line through the block.
        const double stroke = std::min(sample(0.04, 0.07), remaining);
        const double along = stroke - reach;
        move({block[0] + d[0] * along, block[1] + d[1] * along, kPushZ}, push_yaw,
             sample(0.03, 0.06), 0.004, 0.6);
        phase_ = Phase::kCheck;
        break;
      }
      case Phase::kCheck: {
        if (remaining < kDoneDistance) {
          move({eef[0] - d[0] * 0.02, eef[1] - d[1] * 0.02, 0.07}, planned_yaw(), transit_speed(),
               0.01);
          phase_ = Phase::kAim;
          break;
        }
        // Offset of the fingers from the line through the block toward the goal.
        const double rx = eef[0] - block[0];
        const double ry = eef[1] - block[1];
        const double lateral = std::fabs(d[0] * ry - d[1] * rx);
        const double behind = -(d[0] * rx + d[1] * ry);
        if (lateral < 0.008 && behind > 0 && behind < reach + 0.02) {
          maybe_pause(0.1);
          phase_ = Phase::kPush;
          plan(obs);
        } else {
          // Lost the line: back off, lift and re-approach from behind.
          const double ex = std::cos(planned_yaw());
          const double ey = std::sin(planned_yaw());
          move({eef[0] - ex * 0.03, eef[1] - ey * 0.03, kPushZ}, planned_yaw(), approach_speed(),
               0.006, 0.5);
          move({eef[0] - ex * 0.03, eef[1] - ey * 0.03, 0.07}, planned_yaw(), transit_speed(),
               0.01);
          phase_ = Phase::kAim;
        }
        break;
      }
    }
  }

 private:
  enum class Phase { kStart, kAim, kPush, kCheck };

  /// Distance from the block centre to its face along -d (where a point pusher touches it),
  /// plus the fingers' half depth.
  static double contact_distance(const Observation& obs, const Vec3& d) {
    const double theta = std::atan2(d[1], d[0]) - box_yaw(quat(obs, "block_quat"));
    const double c = std::max(std::fabs(std::cos(theta)), std::fabs(std::sin(theta)));
    return kHalf / c + kFingerHalf;
  }

  Phase phase_ = Phase::kStart;
};

}  // namespace

std::unique_ptr<Expert> make_push_expert(double fs, const ControllerConfig& c,
                                         const ExpertConfig& e) {
  return std::make_unique<PushExpert>(fs, c, e);
}

}  // namespace trajcat::sim
