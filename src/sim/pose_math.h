#pragma once
// Small rotation helpers over MuJoCo's quaternion convention (w, x, y, z) and world-frame
// axis-angle vectors (direction = axis, norm = angle in rad).

#include <algorithm>
#include <array>
#include <cmath>

#include <mujoco/mujoco.h>

namespace trajcat::sim {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;

inline Quat quat_mul(const Quat& a, const Quat& b) {
  Quat r;
  mju_mulQuat(r.data(), a.data(), b.data());
  return r;
}

inline Quat quat_conj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }

/// exp: rotation by |v| rad about v.
inline Quat quat_from_rotvec(const Vec3& v) {
  double angle = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (angle < 1e-12) return {1, 0, 0, 0};
  double s = std::sin(0.5 * angle) / angle;
  return {std::cos(0.5 * angle), v[0] * s, v[1] * s, v[2] * s};
}

/// log: the rotation vector of q (angle in [0, π]).
inline Vec3 rotvec_from_quat(const Quat& q) {
  Vec3 v;
  mju_quat2Vel(v.data(), q.data(), 1.0);
  return v;
}

/// World-frame rotation vector taking orientation `from` to `to`: to = exp(v) · from.
inline Vec3 rotation_error(const Quat& to, const Quat& from) {
  return rotvec_from_quat(quat_mul(to, quat_conj(from)));
}

inline Quat quat_from_mat(const double* mat9) {
  Quat q;
  mju_mat2Quat(q.data(), mat9);
  return q;
}

inline Quat quat_from_yaw(double yaw) { return {std::cos(0.5 * yaw), 0, 0, std::sin(0.5 * yaw)}; }

/// Yaw (rotation about world z) of a frame whose orientation is `q`, from its x axis.
inline double yaw_of(const Quat& q) {
  double mat[9];
  mju_quat2Mat(mat, q.data());
  return std::atan2(mat[3], mat[0]);
}

/// Heading of a box-like body, defined modulo π/2: the yaw of whichever body axis lies closest
/// to horizontal (so a cube resting on any face has a meaningful heading).
inline double box_yaw(const Quat& q) {
  double m[9];
  mju_quat2Mat(m, q.data());
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::fabs(m[6 + i]) < std::fabs(m[6 + best])) best = i;
  }
  return std::atan2(m[3 + best], m[best]);
}

/// Angle (rad) between world z and the nearest of a box's body axes: 0 when it rests flat on
/// any face.
inline double box_tilt(const Quat& q) {
  double m[9];
  mju_quat2Mat(m, q.data());
  double c = std::max({std::fabs(m[6]), std::fabs(m[7]), std::fabs(m[8])});
  return std::acos(std::min(1.0, c));
}

inline double norm3(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/// Wraps an angle to (-π, π].
inline double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace trajcat::sim
