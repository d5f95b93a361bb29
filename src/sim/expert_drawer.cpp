// Expert for drawer: grasp the handle, pull the drawer open, let go; pick the cube, lower it
// into the open drawer, let go; grasp the handle again and push the drawer shut. Each stage is
// checked from the observation and repeated when it did not take.

#include <algorithm>
#include <cmath>

#include "sim/experts.h"
#include "sim/scripted_expert.h"

namespace trajcat::sim {
namespace {

constexpr double kCubeHalf = 0.02;
constexpr double kSafeZ = 0.17;           // end-effector height that clears the cabinet (m)
constexpr double kDropX = -0.06;          // cube target along the drawer, in the drawer frame
constexpr double kHandleToDrawer = 0.14;  // handle grasp point to drawer-frame origin, along x

class DrawerExpert final : public ScriptedExpert {
 public:
  using ScriptedExpert::ScriptedExpert;

 protected:
  void restart() override {
    phase_ = Phase::kOpen;
    attempts_ = 0;
    opening_ = sample(0.12, 0.14);
  }

  void plan(const Observation& obs) override {
    const Vec3 eef = vec3(obs, "eef_pos");
    const Vec3 handle = vec3(obs, "handle_pos");
    const Vec3 cube = vec3(obs, "cube_pos");
    const double opening = scalar(obs, "drawer_opening");
    const double eef_yaw = yaw_of(quat(obs, "eef_quat"));
    switch (phase_) {
      case Phase::kOpen: {
        grasp_handle(eef, handle, eef_yaw);
        const double pulled_x = handle[0] - opening_ + opening;  // handle at the planned opening
        move({pulled_x, handle[1], handle[2]}, 0.0, sample(0.05, 0.08), 0.006, 0.8);
        grip(-1, sample(0.25, 0.4));
        move({pulled_x, handle[1], kSafeZ}, 0.0, transit_speed(), 0.01);
        phase_ = Phase::kCheckOpen;
        break;
      }
      case Phase::kCheckOpen:
        phase_ = opening < 0.1 ? Phase::kOpen : Phase::kPick;  // kOpen: the handle slipped
        plan(obs);
        break;
      case Phase::kPick:
        queue_grasp(obs, cube, box_yaw(quat(obs, "cube_quat")), {handle}, 0.004, kSafeZ);
        phase_ = Phase::kLift;
        break;
      case Phase::kLift:
        move({eef[0], eef[1], eef[2] + sample(0.04, 0.07)}, planned_yaw(), approach_speed() * 2,
             0.01);
        phase_ = Phase::kPlace;
        break;
      case Phase::kPlace: {
        const bool held =
            cube[2] > kCubeHalf + 0.005 && std::hypot(eef[0] - cube[0], eef[1] - cube[1]) < 0.03;
        if (!held) {
          grip(-1, 0.3);
          phase_ = Phase::kPick;
          break;
        }
        const double drawer_x = handle[0] + kHandleToDrawer;  // drawer frame origin (world)
        // Along the drawer the open part leaves ~2 cm either side of the cube: aim tightly
        // there, loosely across.
        const Vec3 target = {drawer_x + kDropX + sample(-0.008, 0.008),
                             handle[1] + sample(-0.02, 0.02), 0.02 + kCubeHalf};
        queue_place(obs, cube, box_yaw(quat(obs, "cube_quat")), target, 0.0, kSafeZ, 0.008);
        phase_ = Phase::kCheckPlaced;
        break;
      }
      case Phase::kCheckPlaced: {
        const double x = cube[0] - (handle[0] + kHandleToDrawer);
        const double y = cube[1] - handle[1];
        const bool inside =
            x > -0.1 + kCubeHalf && x < 0.0 && std::fabs(y) < 0.085 - kCubeHalf && cube[2] < 0.09;
        phase_ = inside ? Phase::kClose : Phase::kPick;
        if (!inside) grip(-1, 0.2);
        plan(obs);
        break;
      }
      case Phase::kClose:
        grasp_handle(eef, handle, eef_yaw);
        // Push a little past closed: the joint limit stops the drawer.
        move({handle[0] + opening + 0.008, handle[1], handle[2]}, 0.0, sample(0.05, 0.08), 0.004,
             0.6);
        grip(-1, sample(0.25, 0.4));
        move({eef[0], eef[1], kSafeZ}, 0.0, transit_speed(), 0.01);
        phase_ = Phase::kCheckClosed;
        break;
      case Phase::kCheckClosed:
        if (opening > 0.01 && attempts_ < 4) {
          ++attempts_;
          phase_ = Phase::kClose;
          plan(obs);
        } else {
          wait(0.5);
        }
        break;
    }
  }

 private:
  enum class Phase { kOpen, kCheckOpen, kPick, kLift, kPlace, kCheckPlaced, kClose, kCheckClosed };

  /// Queues: open, rise to a safe height if low, hover above the handle, descend, close.
  void grasp_handle(const Vec3& eef, const Vec3& handle, double eef_yaw) {
    if (gripper_command() > -1) grip(-1, 0.25);
    const Vec3 hover = jitter({handle[0], handle[1], handle[2] + sample(0.06, 0.09)}, 0.004, 0.005);
    if (eef[2] < hover[2] - 0.02) move({eef[0], eef[1], hover[2]}, eef_yaw, transit_speed(), 0.01);
    move(hover, 0.0, transit_speed(), 0.008);
    maybe_pause(0.2);
    move_with_miss(jitter(handle, 0.0015, 0.002), 0.0, approach_speed());
    grip(1, grip_settle());
  }

  Phase phase_ = Phase::kOpen;
  int attempts_ = 0;
  double opening_ = 0.13;
};

}  // namespace

std::unique_ptr<Expert> make_drawer_expert(double fs, const ControllerConfig& c,
                                           const ExpertConfig& e) {
  return std::make_unique<DrawerExpert>(fs, c, e);
}

}  // namespace trajcat::sim
