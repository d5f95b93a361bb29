#pragma once
/// The robot: a 7-DoF arm with Panda-like kinematics and a parallel-jaw gripper, written in the
/// project's own MJCF from primitives (capsules, cylinders, boxes; no meshes). Joint position
/// actuators; physics timestep 2 ms. World frame: table top at z = 0, x away from the robot,
/// robot base at (-0.5, 0, 0). With every joint at zero all link frames align with the world
/// and the gripper points down (-z) with its fingers opening along y.

#include <array>
#include <string>

#include <mujoco/mujoco.h>

namespace trajcat::sim {

constexpr int kArmDof = 7;
constexpr double kPhysicsTimestep = 0.002;  ///< s
constexpr double kFingerTravel = 0.04;      ///< m per finger; opening = 2 · finger position
constexpr double kTableHalfX = 0.55;        ///< table top half extents (m), centred at x = -0.15
constexpr double kTableHalfY = 0.5;
/// Home posture (rad): gripper pointing down about 0.3 m above the table centre.
constexpr std::array<double, kArmDof> kHomePosture = {0.0, 0.15, 0.0, -2.25, 0.0, 2.4, 0.0};

/// MJCF fragments of the robot, for scene_mjcf().
std::string robot_defaults_mjcf();   ///< inside <default>
std::string robot_body_mjcf();       ///< inside <worldbody>
std::string robot_actuators_mjcf();  ///< inside <actuator>

/// Where the robot lives inside a compiled model.
struct RobotIndex {
  std::array<int, kArmDof> qpos{};      ///< qpos addresses of joint1..joint7
  std::array<int, kArmDof> dof{};       ///< dof addresses of joint1..joint7
  std::array<int, kArmDof> actuator{};  ///< actuator ids of joint1..joint7
  std::array<double, kArmDof> lower{};  ///< joint limits (rad)
  std::array<double, kArmDof> upper{};
  std::array<int, 2> finger_qpos{};  ///< left, right finger slide joints
  std::array<int, 2> finger_dof{};
  std::array<int, 2> finger_actuator{};
  std::array<int, 2> finger_body{};
  int hand_body = -1;
  int eef_site = -1;  ///< between the finger pads; its frame is the end-effector frame

  /// Resolves every name; throws trajcat::Error when the model lacks one.
  explicit RobotIndex(const mjModel* model);
  RobotIndex() = default;

  /// Distance between the finger pads (m), 0 when closed.
  double gripper_opening(const mjData* data) const;
  /// True when geom `geom` belongs to the hand or a finger.
  bool is_gripper_geom(const mjModel* model, int geom) const;
};

}  // namespace trajcat::sim
