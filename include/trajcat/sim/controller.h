#pragma once
/// Delta end-effector controller (LIBERO / robomimic style) over the arm's joint position
/// actuators, usable at any control rate.
///
/// Action, 7 values each in [-1, 1]; an arm component is a per-step displacement in units of
/// d_max = v_max / f_ref (position) and w_max / f_ref (rotation), f_ref = reference_rate:
///   [0:3] position delta, world frame: one step moves the end effector by a · v_max / f_ref m
///   [3:6] rotation delta, world-frame axis-angle: a · w_max / f_ref rad per step
///   [6]   gripper: -1 fully open (80 mm), +1 closed; intermediate values are proportional
/// So the same motion at a higher rate means smaller per-step actions (LIBERO / robomimic /
/// robosuite semantics): with f_ref = 10 Hz, a = 1 is full speed at 10 Hz and a = 0.2 at 50 Hz.
/// Each arm component is further limited to the velocity limit, |a| · d_max ≤ v_max / fs
/// (w_max / fs), i.e. |a| ≤ speed_limit() = min(1, f_ref / fs); Env counts such clipping.
///
/// One control step runs substeps = round(1 / (fs · dt)) physics steps (dt = 2 ms). The target
/// pose is the pose at the start of the step plus the delta. Within the step the reference moves
/// linearly from the start pose to the target, and at every physics step damped least squares on
/// mj_jacSite maps the reference error (plus a velocity feed-forward) to joint targets, with a
/// null-space pull toward the home posture. Gravity and Coriolis forces on the robot are
/// compensated (qfrc_applied = qfrc_bias on the robot's dofs), as in robosuite's OSC.

#include <array>
#include <vector>

#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "trajcat/sim/robot.h"

namespace trajcat::sim {

constexpr int kActionDim = 7;
using Action = std::array<float, kActionDim>;
/// Names of the action components, in order.
constexpr std::array<const char*, kActionDim> kActionNames = {"dx",  "dy",  "dz",     "drx",
                                                              "dry", "drz", "gripper"};

struct ControllerConfig {
  double max_linear_speed = 0.5;   ///< v_max (m/s): the end effector's speed limit per axis
  double max_angular_speed = 1.5;  ///< w_max (rad/s): the rotation speed limit per axis
  /// f_ref (Hz): the rate at which an arm action of 1 is full speed. Position action 1 ≙
  /// d_max = v_max / f_ref m per step, rotation action 1 ≙ w_max / f_ref rad per step.
  double reference_rate = 10.0;
  double ik_damping = 0.05;           ///< λ of damped least squares (m, rad)
  double nullspace_gain = 0.05;       ///< null-space pull toward the home posture, as a fraction of
                                      ///< the joint servo stiffness
  double velocity_feedforward = 1.0;  ///< 0..1: joint-velocity lead term in the position targets
};

void to_json(nlohmann::json& j, const ControllerConfig& c);
void from_json(const nlohmann::json& j, ControllerConfig& c);

/// substeps for a control rate: round(1 / (fs · dt)), at least 1. Throws trajcat::Error for a
/// rate that is not finite and positive, or faster than the physics (fs > 1 / dt).
int substeps_for_rate(double fs, double dt = kPhysicsTimestep);

class DeltaEeController {
 public:
  /// Throws trajcat::Error for a bad rate or config.
  DeltaEeController(const mjModel* model, ControllerConfig config, double fs);

  const ControllerConfig& config() const { return config_; }
  double fs() const { return fs_; }
  int substeps() const { return substeps_; }
  const RobotIndex& robot() const { return robot_; }
  /// d_max for position (m per step per unit action): v_max / f_ref.
  double max_step_linear() const { return config_.max_linear_speed / config_.reference_rate; }
  /// d_max for rotation (rad per step per unit action): w_max / f_ref.
  double max_step_angular() const { return config_.max_angular_speed / config_.reference_rate; }
  /// The largest |a| of an arm component the velocity limit allows at this rate (unitless):
  /// min(1, f_ref / fs), so that |a| · d_max ≤ v_max / fs.
  double speed_limit() const { return speed_limit_; }

  /// Applies one action (already finite and within [-1, 1]) for substeps() physics steps and
  /// leaves `data` forward-computed (positions, contacts) at the resulting state. Arm components
  /// beyond ±speed_limit() act as that limit (Env clips and counts them before).
  void step(mjData* data, const std::array<double, kActionDim>& action);

  /// Sets the joint targets to hold the current posture and gripper opening (after a reset).
  void hold(mjData* data) const;

 private:
  void physics_substep(mjData* data, int k);

  const mjModel* model_;
  ControllerConfig config_;
  double fs_;
  int substeps_;
  double speed_limit_;
  RobotIndex robot_;
  // Per-control-step plan (set at the start of step()).
  std::array<double, 3> start_pos_{};
  std::array<double, 4> start_quat_{};
  std::array<double, 3> delta_pos_{};
  std::array<double, 3> delta_rot_{};
  double gripper_target_ = kFingerTravel;
  std::vector<double> jac_buffer_;  ///< 6 x nv site Jacobian
};

}  // namespace trajcat::sim
