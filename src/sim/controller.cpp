#include "trajcat/sim/controller.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/pose_math.h"
#include "trajcat/core/error.h"
#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {

void to_json(nlohmann::json& j, const ControllerConfig& c) {
  j = {{"type", "delta_eef_dls_ik"},
       {"max_linear_speed", c.max_linear_speed},
       {"max_angular_speed", c.max_angular_speed},
       {"reference_rate", c.reference_rate},
       {"ik_damping", c.ik_damping},
       {"nullspace_gain", c.nullspace_gain},
       {"velocity_feedforward", c.velocity_feedforward}};
}

void from_json(const nlohmann::json& j, ControllerConfig& c) {
  c.max_linear_speed = j.value("max_linear_speed", c.max_linear_speed);
  c.max_angular_speed = j.value("max_angular_speed", c.max_angular_speed);
  c.reference_rate = j.value("reference_rate", c.reference_rate);
  c.ik_damping = j.value("ik_damping", c.ik_damping);
  c.nullspace_gain = j.value("nullspace_gain", c.nullspace_gain);
  c.velocity_feedforward = j.value("velocity_feedforward", c.velocity_feedforward);
}

int substeps_for_rate(double fs, double dt) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "control rate {} Hz: expected a positive number", fs);
  TRAJCAT_CHECK(fs <= 1.0 / dt + 1e-9,
                "control rate {} Hz is faster than the physics ({} Hz, timestep {} s)", fs,
                1.0 / dt, dt);
  return std::max(1, static_cast<int>(std::lround(1.0 / (fs * dt))));
}

DeltaEeController::DeltaEeController(const mjModel* model, ControllerConfig config, double fs)
    : model_(model),
      config_(config),
      fs_(fs),
      substeps_(substeps_for_rate(fs, model->opt.timestep)),
      speed_limit_(std::min(1.0, config.reference_rate / fs)),
      robot_(model) {
  TRAJCAT_CHECK(config_.max_linear_speed > 0 && config_.max_angular_speed > 0,
                "controller: max_linear_speed {} m/s and max_angular_speed {} rad/s must be > 0",
                config_.max_linear_speed, config_.max_angular_speed);
  TRAJCAT_CHECK(std::isfinite(config_.reference_rate) && config_.reference_rate > 0,
                "controller: reference_rate {} Hz (f_ref, where an action of 1 is full speed) "
                "must be a positive number",
                config_.reference_rate);
  TRAJCAT_CHECK(config_.ik_damping > 0, "controller: ik_damping {} must be > 0",
                config_.ik_damping);
  TRAJCAT_CHECK(config_.velocity_feedforward >= 0 && config_.velocity_feedforward <= 1,
                "controller: velocity_feedforward {} must be in [0, 1]",
                config_.velocity_feedforward);
}

void DeltaEeController::hold(mjData* data) const {
  for (int i = 0; i < kArmDof; ++i) data->ctrl[robot_.actuator[i]] = data->qpos[robot_.qpos[i]];
  for (int i = 0; i < 2; ++i) {
    data->ctrl[robot_.finger_actuator[i]] = data->qpos[robot_.finger_qpos[i]];
  }
}

void DeltaEeController::step(mjData* data, const std::array<double, kActionDim>& action) {
  const double per_step_linear = max_step_linear();
  const double per_step_angular = max_step_angular();
  for (int i = 0; i < 3; ++i) {
    delta_pos_[i] = std::clamp(action[i], -speed_limit_, speed_limit_) * per_step_linear;
    delta_rot_[i] = std::clamp(action[3 + i], -speed_limit_, speed_limit_) * per_step_angular;
  }
  gripper_target_ = kFingerTravel * 0.5 * (1.0 - action[6]);
  for (int k = 0; k < substeps_; ++k) physics_substep(data, k);
  mj_forward(model_, data);
}

namespace {

/// J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ for the 6 × 7 Jacobian J of the end-effector site over the arm's
/// dofs, with A = J Jᵀ + λ² I Cholesky-factored once per substep.
struct DampedPinv {
  double J[6][kArmDof];
  double A[36];

  DampedPinv(const mjModel* model, mjData* data, const RobotIndex& robot, int site, double damping,
             std::vector<double>& jac) {
    const int nv = model->nv;
    jac.resize(6 * nv);
    mj_jacSite(model, data, jac.data(), jac.data() + 3 * nv, site);
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < kArmDof; ++c) J[r][c] = jac[r * nv + robot.dof[c]];
    }
    const double lambda2 = damping * damping;
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) {
        double sum = r == c ? lambda2 : 0.0;
        for (int i = 0; i < kArmDof; ++i) sum += J[r][i] * J[c][i];
        A[6 * r + c] = sum;
      }
    }
    mju_cholFactor(A, 6, 1e-12);
  }

  /// joint = J⁺ · task (task: 6 values, joint: kArmDof values).
  void apply(const double* task, double* joint) const {
    double y[6];
    mju_cholSolve(y, A, task, 6);
    for (int c = 0; c < kArmDof; ++c) {
      joint[c] = 0;
      for (int r = 0; r < 6; ++r) joint[c] += J[r][c] * y[r];
    }
  }
};

}  // namespace

void DeltaEeController::physics_substep(mjData* data, int k) {
  mj_step1(model_, data);
  const int site = robot_.eef_site;
  const Vec3 pos = {data->site_xpos[3 * site], data->site_xpos[3 * site + 1],
                    data->site_xpos[3 * site + 2]};
  const Quat quat = quat_from_mat(data->site_xmat + 9 * site);
  if (k == 0) {
    start_pos_ = pos;
    start_quat_ = quat;
  }
  // Reference: linear in position, geodesic in rotation, reaching the target at the last substep.
  const double s = static_cast<double>(k + 1) / substeps_;
  Vec3 scaled_rot = {s * delta_rot_[0], s * delta_rot_[1], s * delta_rot_[2]};
  const Quat ref_quat = quat_mul(quat_from_rotvec(scaled_rot), start_quat_);
  const Vec3 rot_err = rotation_error(ref_quat, quat);
  double error[6];
  double velocity[6];
  const double duration = substeps_ * model_->opt.timestep;
  for (int i = 0; i < 3; ++i) {
    error[i] = start_pos_[i] + s * delta_pos_[i] - pos[i];
    error[3 + i] = rot_err[i];
    velocity[i] = delta_pos_[i] / duration;
    velocity[3 + i] = delta_rot_[i] / duration;
  }

  const DampedPinv pinv(model_, data, robot_, site, config_.ik_damping, jac_buffer_);
  double dq[kArmDof];
  double qd[kArmDof];
  pinv.apply(error, dq);
  pinv.apply(velocity, qd);
  // Null space: (I - J⁺J) · gain · (q_home - q).
  double pull[kArmDof];
  for (int i = 0; i < kArmDof; ++i) {
    pull[i] = config_.nullspace_gain * (kHomePosture[i] - data->qpos[robot_.qpos[i]]);
  }
  double task_pull[6];
  for (int r = 0; r < 6; ++r) {
    task_pull[r] = 0;
    for (int c = 0; c < kArmDof; ++c) task_pull[r] += pinv.J[r][c] * pull[c];
  }
  double back[kArmDof];
  pinv.apply(task_pull, back);

  for (int i = 0; i < kArmDof; ++i) {
    const int act = robot_.actuator[i];
    const double kp = model_->actuator_gainprm[act * mjNGAIN];
    const double kv = model_->dof_damping[robot_.dof[i]];
    double target = data->qpos[robot_.qpos[i]] + dq[i] + pull[i] - back[i];
    target += config_.velocity_feedforward * (kv / kp) * qd[i];
    data->ctrl[act] = std::clamp(target, robot_.lower[i], robot_.upper[i]);
  }
  for (int i = 0; i < 2; ++i) data->ctrl[robot_.finger_actuator[i]] = gripper_target_;
  // Gravity and Coriolis compensation on the robot's own dofs.
  for (int i = 0; i < kArmDof; ++i) {
    data->qfrc_applied[robot_.dof[i]] = data->qfrc_bias[robot_.dof[i]];
  }
  for (int i = 0; i < 2; ++i) {
    data->qfrc_applied[robot_.finger_dof[i]] = data->qfrc_bias[robot_.finger_dof[i]];
  }
  mj_step2(model_, data);
}

}  // namespace trajcat::sim
