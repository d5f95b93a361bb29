#include "sim/scripted_expert.h"

#include <algorithm>
#include <cmath>

#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

constexpr uint64_t kExpertStream = 2;
constexpr double kYawTolerance = 0.035;  // rad
constexpr double kYawSpeed = 0.8;        // rad/s average for gripper turns

double min_jerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}

/// Scales a triplet so its largest component is within [-bound, bound] (keeps the direction).
void limit(float* a, float bound) {
  float m = std::max({std::fabs(a[0]), std::fabs(a[1]), std::fabs(a[2])});
  if (m > bound) {
    for (int i = 0; i < 3; ++i) a[i] = std::clamp(a[i] / m * bound, -bound, bound);
  }
}

}  // namespace

ScriptedExpert::ScriptedExpert(double fs, const ControllerConfig& controller,
                               const ExpertConfig& config)
    : fs_(fs), controller_(controller), config_(config) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "expert: control rate {} Hz must be positive", fs);
  TRAJCAT_CHECK(std::isfinite(controller.reference_rate) && controller.reference_rate > 0,
                "expert: controller reference_rate {} Hz must be positive",
                controller.reference_rate);
  // The controller's velocity limit in action units, rounded down to a float so that the
  // float32 action never exceeds it (and is never counted as speed-clipped).
  const double speed_limit = std::min(1.0, controller.reference_rate / fs);
  speed_limit_ = static_cast<float>(speed_limit);
  if (speed_limit_ > speed_limit) speed_limit_ = std::nextafter(speed_limit_, 0.0f);
  TRAJCAT_CHECK(config.speed_scale > 0 && config.speed_scale <= 1.3,
                "expert: speed_scale {} must be in (0, 1.3]", config.speed_scale);
}

void ScriptedExpert::reset(uint64_t seed) {
  rng_ = Rng(seed, kExpertStream);
  steps_ = 0;
  queue_.clear();
  gripper_ = queued_gripper_ = -1.0;
  last_yaw_ = 0;
  have_ref_ = false;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 2; ++k) {
      tremor_amp_[axis][k] = config_.variability ? rng_.uniform(0.0001, 0.0004) : 0.0;
      tremor_freq_[axis][k] = rng_.uniform(0.3, 1.5);
      tremor_phase_[axis][k] = rng_.uniform(0, 2 * M_PI);
    }
  }
  restart();
}

// ---- queue ------------------------------------------------------------------------------

void ScriptedExpert::move(const Vec3& goal, double yaw, double speed, double tolerance,
                          double patience) {
  Motion m;
  m.kind = Kind::kMove;
  m.goal = goal;
  m.yaw = yaw;
  m.speed = speed;
  m.tolerance = tolerance;
  m.patience = patience;
  m.gripper = queued_gripper_;
  queue_.push_back(m);
  last_yaw_ = yaw;
}

void ScriptedExpert::move_with_miss(const Vec3& goal, double yaw, double speed, double tolerance) {
  if (variable() && rng_.bernoulli(0.15)) {
    double angle = rng_.uniform(0, 2 * M_PI);
    double r = rng_.uniform(0.008, 0.02);
    Vec3 miss = {goal[0] + r * std::cos(angle), goal[1] + r * std::sin(angle),
                 goal[2] + rng_.uniform(0.0, 0.01)};
    move(miss, yaw, speed, 0.006, 0.5);
    if (rng_.bernoulli(0.5)) wait(rng_.uniform(0.1, 0.3));
    move(goal, yaw, std::min(speed, 0.05), tolerance);
  } else {
    move(goal, yaw, speed, tolerance);
  }
}

void ScriptedExpert::wait(double seconds) {
  Motion m;
  m.kind = Kind::kWait;
  m.duration = seconds;
  m.gripper = queued_gripper_;
  queue_.push_back(m);
}

void ScriptedExpert::grip(double command, double settle) {
  queued_gripper_ = command;
  wait(settle);
}

void ScriptedExpert::maybe_pause(double p) {
  if (variable() && rng_.bernoulli(p)) wait(rng_.uniform(0.1, 0.6));
}

// ---- composite motions -------------------------------------------------------------------

void ScriptedExpert::queue_grasp(const Observation& obs, const Vec3& obj, double obj_yaw,
                                 const std::vector<Vec3>& obstacles, double grasp_dz,
                                 double clear_z) {
  const double current = yaw_of(quat(obs, "eef_quat"));
  double yaw = closest_yaw(obj_yaw, current, M_PI / 2);
  const Vec3* nearest = nullptr;
  double nearest_distance = 0.2;  // obstacles farther than this cannot touch the palm
  for (const Vec3& o : obstacles) {
    double d = std::hypot(o[0] - obj[0], o[1] - obj[1]);
    if (d < nearest_distance) {
      nearest_distance = d;
      nearest = &o;
    }
  }
  if (nearest) {
    // The palm is long along the gripper's y axis: keep that axis across the obstacle.
    auto along_palm = [&](double y) {
      return std::fabs(-std::sin(y) * ((*nearest)[0] - obj[0]) +
                       std::cos(y) * ((*nearest)[1] - obj[1]));
    };
    const double other = closest_yaw(obj_yaw + M_PI / 2, current, M_PI);
    const double first = closest_yaw(yaw, current, M_PI);
    yaw = along_palm(other) < along_palm(first) ? other : first;
  }
  if (queued_gripper_ > -1) grip(-1, 0.3);
  const Vec3 eef = vec3(obs, "eef_pos");
  const Vec3 hover = jitter({obj[0], obj[1], obj[2] + sample(0.07, 0.11)}, 0.005, 0.01);
  if (clear_z > hover[2]) {
    if (eef[2] < clear_z) move({eef[0], eef[1], clear_z}, current, transit_speed(), 0.01);
    move({hover[0], hover[1], clear_z}, yaw, transit_speed(), 0.01);
  }
  move(hover, yaw, transit_speed(), 0.01);
  maybe_pause();
  move_with_miss(jitter({obj[0], obj[1], obj[2] + grasp_dz}, 0.0015, 0.001), yaw, approach_speed());
  grip(1, grip_settle());
}

void ScriptedExpert::queue_place(const Observation& obs, const Vec3& obj, double obj_yaw,
                                 const Vec3& target, double target_yaw, double carry_z,
                                 double drop) {
  const Vec3 eef = vec3(obs, "eef_pos");
  const double eef_yaw = yaw_of(quat(obs, "eef_quat"));
  // The held object's offset from the gripper, kept while carrying.
  const Vec3 offset = {eef[0] - obj[0], eef[1] - obj[1], eef[2] - obj[2]};
  const double relative = wrap_angle(obj_yaw - eef_yaw);
  const double in_hand = relative - std::round(relative / (M_PI / 2)) * (M_PI / 2);
  const double yaw = closest_yaw(target_yaw - in_hand, eef_yaw, M_PI / 2);
  const double up = carry_z + offset[2];
  move({eef[0], eef[1], std::max(up, eef[2])}, eef_yaw, transit_speed(), 0.01);
  move(jitter({target[0] + offset[0], target[1] + offset[1], up}, 0.004, 0.005), yaw,
       transit_speed(), 0.008);
  maybe_pause(0.2);
  Vec3 above = {target[0] + offset[0], target[1] + offset[1], target[2] + offset[2] + 0.02};
  move(above, yaw, approach_speed(), 0.003);
  move({above[0], above[1], target[2] + offset[2] + drop}, yaw, approach_speed() * 0.6, 0.002);
  grip(-1, sample(0.3, 0.5));
  move({above[0], above[1], above[2] + sample(0.05, 0.08)}, yaw, approach_speed() * 1.5, 0.01);
}

// ---- variability --------------------------------------------------------------------------

double ScriptedExpert::transit_speed() { return config_.speed_scale * sample(0.10, 0.19); }

double ScriptedExpert::approach_speed() { return config_.speed_scale * sample(0.035, 0.07); }

double ScriptedExpert::grip_settle() { return sample(0.35, 0.6); }

Vec3 ScriptedExpert::jitter(const Vec3& p, double sigma_xy, double sigma_z) {
  if (!variable()) return p;
  auto noise = [&](double sigma) { return std::clamp(rng_.normal(), -2.5, 2.5) * sigma; };
  return {p[0] + noise(sigma_xy), p[1] + noise(sigma_xy), p[2] + noise(sigma_z)};
}

// ---- observation helpers ------------------------------------------------------------------

Vec3 ScriptedExpert::vec3(const Observation& obs, const std::string& name) {
  auto it = obs.find(name);
  TRAJCAT_CHECK(it != obs.end() && it->second.size() >= 3,
                "expert: observation stream '{}' missing or shorter than 3", name);
  return {it->second[0], it->second[1], it->second[2]};
}

Quat ScriptedExpert::quat(const Observation& obs, const std::string& name) {
  auto it = obs.find(name);
  TRAJCAT_CHECK(it != obs.end() && it->second.size() == 4,
                "expert: observation stream '{}' missing or not a quaternion", name);
  return {it->second[0], it->second[1], it->second[2], it->second[3]};
}

double ScriptedExpert::scalar(const Observation& obs, const std::string& name, int index) {
  auto it = obs.find(name);
  TRAJCAT_CHECK(it != obs.end() && static_cast<int>(it->second.size()) > index,
                "expert: observation stream '{}' missing or shorter than {}", name, index + 1);
  return it->second[static_cast<size_t>(index)];
}

double ScriptedExpert::closest_yaw(double yaw, double current, double period) {
  double k = std::round((current - yaw) / period);
  return yaw + k * period;
}

bool ScriptedExpert::lifted_in_hand(const Vec3& eef, const Vec3& obj, double half) {
  return obj[2] > half + 0.02 && std::fabs(eef[2] - obj[2]) < 0.03 &&
         std::hypot(eef[0] - obj[0], eef[1] - obj[1]) < 0.03;
}

// ---- tracking -----------------------------------------------------------------------------

void ScriptedExpert::start(Motion& m, const Vec3& pos, double yaw) {
  m.started = true;
  m.t0 = time();
  if (m.kind == Kind::kWait) {
    m.goal = have_ref_ ? ref_goal_ : pos;
    m.yaw = have_ref_ ? ref_yaw_ : yaw;
    m.start = m.goal;
    m.start_yaw = m.yaw;
    return;
  }
  m.start = pos;
  m.start_yaw = yaw;
  double dist = std::sqrt(std::pow(m.goal[0] - pos[0], 2) + std::pow(m.goal[1] - pos[1], 2) +
                          std::pow(m.goal[2] - pos[2], 2));
  double turn = std::fabs(wrap_angle(m.yaw - yaw));
  m.duration = std::max({0.3, dist / m.speed, turn / kYawSpeed});
}

bool ScriptedExpert::finished(const Motion& m, const Vec3& pos, double yaw) const {
  const double t = time();
  if (t < m.t0 + m.duration - 1e-9) return false;
  if (m.kind == Kind::kWait) return true;
  double err = std::sqrt(std::pow(m.goal[0] - pos[0], 2) + std::pow(m.goal[1] - pos[1], 2) +
                         std::pow(m.goal[2] - pos[2], 2));
  if (err <= m.tolerance && std::fabs(wrap_angle(m.yaw - yaw)) <= kYawTolerance) return true;
  return t >= m.t0 + m.duration + m.patience;
}

void ScriptedExpert::reference(const Motion& m, double t, Vec3& pos, double& yaw) const {
  double s = m.duration > 0 ? min_jerk((t - m.t0) / m.duration) : 1.0;
  for (int i = 0; i < 3; ++i) pos[i] = m.start[i] + s * (m.goal[i] - m.start[i]);
  yaw = m.start_yaw + s * wrap_angle(m.yaw - m.start_yaw);
}

Vec3 ScriptedExpert::tremor(double t) const {
  Vec3 d{};
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 2; ++k) {
      d[axis] += tremor_amp_[axis][k] *
                 std::sin(2 * M_PI * tremor_freq_[axis][k] * t + tremor_phase_[axis][k]);
    }
  }
  return d;
}

Action ScriptedExpert::act(const Observation& obs) {
  const Vec3 pos = vec3(obs, "eef_pos");
  const Quat q = quat(obs, "eef_quat");
  const double yaw = yaw_of(q);
  for (int guard = 0; guard < 64; ++guard) {
    if (queue_.empty()) plan(obs);
    TRAJCAT_CHECK(!queue_.empty(), "expert: the task plan queued no motion at t = {} s", time());
    Motion& m = queue_.front();
    if (!m.started) start(m, pos, yaw);
    if (!finished(m, pos, yaw)) break;
    ref_goal_ = m.goal;
    ref_yaw_ = m.yaw;
    have_ref_ = true;
    queue_.pop_front();
  }
  TRAJCAT_CHECK(!queue_.empty() && !finished(queue_.front(), pos, yaw),
                "expert: the task plan never produced an unfinished motion at t = {} s", time());
  const Motion& m = queue_.front();
  const double t_next = time() + 1.0 / fs_;
  Vec3 ref;
  double ref_yaw;
  reference(m, t_next, ref, ref_yaw);
  Vec3 shake = tremor(t_next);
  Action a{};
  // An action is the desired per-step displacement in units of d_max = v_max / f_ref (w_max /
  // f_ref): the same motion at a higher rate gives proportionally smaller actions.
  const double linear = controller_.max_linear_speed / controller_.reference_rate;
  const double angular = controller_.max_angular_speed / controller_.reference_rate;
  for (int i = 0; i < 3; ++i) a[i] = static_cast<float>((ref[i] + shake[i] - pos[i]) / linear);
  Vec3 rot = rotation_error(quat_from_yaw(ref_yaw), q);
  for (int i = 0; i < 3; ++i) a[3 + i] = static_cast<float>(rot[i] / angular);
  limit(a.data(), speed_limit_);
  limit(a.data() + 3, speed_limit_);
  gripper_ = m.gripper;
  a[6] = static_cast<float>(gripper_);
  ++steps_;
  return a;
}

}  // namespace trajcat::sim
