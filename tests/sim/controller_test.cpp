// The delta end-effector controller: rate → substeps, reaching random targets within 5 mm / 3°,
// an action being a per-step displacement in units of d_max = v_max / f_ref (so the same motion
// at a higher rate needs smaller actions), and the velocity limit v_max / fs per step.

#include "trajcat/sim/controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/pose_math.h"
#include "trajcat/core/error.h"
#include "trajcat/sim/mujoco_model.h"
#include "trajcat/sim/random.h"
#include "trajcat/sim/scene_mjcf.h"

namespace trajcat::sim {
namespace {

struct Arm {
  explicit Arm(double fs)
      : model(compile_mjcf(scene_mjcf("empty", {}), "empty")),
        data(make_data(model.get())),
        controller(model.get(), ControllerConfig{}, fs) {
    const RobotIndex& r = controller.robot();
    for (int i = 0; i < kArmDof; ++i) data->qpos[r.qpos[i]] = kHomePosture[i];
    for (int i = 0; i < 2; ++i) data->qpos[r.finger_qpos[i]] = kFingerTravel;
    mj_forward(model.get(), data.get());
  }
  Vec3 pos() const {
    const double* p = data->site_xpos + 3 * controller.robot().eef_site;
    return {p[0], p[1], p[2]};
  }
  Quat quat() const { return quat_from_mat(data->site_xmat + 9 * controller.robot().eef_site); }

  ModelPtr model;
  DataPtr data;
  DeltaEeController controller;
};

TEST(ControllerTest, SubstepsFollowTheRate) {
  EXPECT_EQ(substeps_for_rate(10), 50);
  EXPECT_EQ(substeps_for_rate(16.7), 30);
  EXPECT_EQ(substeps_for_rate(25), 20);
  EXPECT_EQ(substeps_for_rate(50), 10);
  EXPECT_EQ(substeps_for_rate(500), 1);
  EXPECT_THROW(substeps_for_rate(0), Error);
  EXPECT_THROW(substeps_for_rate(-5), Error);
  EXPECT_THROW(substeps_for_rate(std::nan("")), Error);
  EXPECT_THROW(substeps_for_rate(1000), Error);  // faster than the 2 ms physics
}

class ControllerRateTest : public ::testing::TestWithParam<double> {};

TEST_P(ControllerRateTest, ReachesRandomTargetsWithin5mmAnd3Degrees) {
  const double fs = GetParam();
  Arm arm(fs);
  Rng rng(7);
  for (int trial = 0; trial < 6; ++trial) {
    const Vec3 target = {rng.uniform(-0.15, 0.15), rng.uniform(-0.2, 0.2), rng.uniform(0.03, 0.3)};
    const Vec3 tilt = {rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), 0.0};
    const Quat goal = quat_mul(quat_from_rotvec(tilt), quat_from_yaw(rng.uniform(-1.5, 1.5)));
    for (int k = 0; k < static_cast<int>(3 * fs); ++k) {
      const Vec3 p = arm.pos();
      const Vec3 rot = rotation_error(goal, arm.quat());
      std::array<double, kActionDim> a{};
      const double limit = arm.controller.speed_limit();
      for (int i = 0; i < 3; ++i) {
        a[i] =
            std::clamp(0.8 * (target[i] - p[i]) / arm.controller.max_step_linear(), -limit, limit);
        a[3 + i] = std::clamp(0.8 * rot[i] / arm.controller.max_step_angular(), -limit, limit);
      }
      a[6] = -1;
      arm.controller.step(arm.data.get(), a);
    }
    const Vec3 p = arm.pos();
    const double pos_err =
        std::hypot(std::hypot(target[0] - p[0], target[1] - p[1]), target[2] - p[2]);
    const double rot_err = norm3(rotation_error(goal, arm.quat())) * 180.0 / M_PI;
    EXPECT_LT(pos_err, 0.005) << "trial " << trial << " at " << fs << " Hz";
    EXPECT_LT(rot_err, 3.0) << "trial " << trial << " at " << fs << " Hz";
  }
}

TEST_P(ControllerRateTest, ConstantActionMovesItsDisplacementEveryStep) {
  // A constant action a moves a · d_max per step, a · d_max · fs per second: a = 0.3 · f_ref / fs
  // is 0.3 · v_max at any rate.
  const double fs = GetParam();
  Arm arm(fs);
  const Vec3 start = arm.pos();
  const double a = 0.3 * ControllerConfig{}.reference_rate / fs;
  const long steps = std::lround(fs);
  for (long k = 0; k < steps; ++k) arm.controller.step(arm.data.get(), {a, 0, 0, 0, 0, 0, -1});
  const double moved = arm.pos()[0] - start[0];
  const double expected = a * arm.controller.max_step_linear() * static_cast<double>(steps);
  EXPECT_NEAR(expected, 0.3 * arm.controller.config().max_linear_speed * steps / fs, 1e-12);
  EXPECT_NEAR(moved, expected, 0.1 * expected) << fs << " Hz";
}

INSTANTIATE_TEST_SUITE_P(Rates, ControllerRateTest, ::testing::Values(10.0, 50.0));

TEST(ControllerTest, SameMotionAtHigherRateMeansSmallerActions) {
  // An action is a per-step displacement in units of d_max = v_max / f_ref (f_ref = 10 Hz): the
  // same 0.15 m/s is a = 0.3 at 10 Hz and a = 0.06 at 50 Hz, and each step moves a · d_max
  // (measured once the arm is moving steadily).
  const ControllerConfig c;
  EXPECT_DOUBLE_EQ(c.reference_rate, 10.0);
  auto per_step = [](double fs, double a) {
    Arm arm(fs);
    const int warmup = static_cast<int>(0.4 * fs);
    for (int k = 0; k < warmup; ++k) arm.controller.step(arm.data.get(), {a, 0, 0, 0, 0, 0, -1});
    const double x0 = arm.pos()[0];
    arm.controller.step(arm.data.get(), {a, 0, 0, 0, 0, 0, -1});
    return arm.pos()[0] - x0;
  };
  const double speed = 0.15;  // m/s
  const double d_max = c.max_linear_speed / c.reference_rate;
  const double a_slow = speed / 10 / d_max;
  const double a_fast = speed / 50 / d_max;
  EXPECT_NEAR(a_slow, 0.3, 1e-12);
  EXPECT_NEAR(a_fast, 0.06, 1e-12);
  const double slow = per_step(10, a_slow);
  const double fast = per_step(50, a_fast);
  EXPECT_NEAR(slow, a_slow * d_max, 0.15 * a_slow * d_max);
  EXPECT_NEAR(fast, a_fast * d_max, 0.15 * a_fast * d_max);
  EXPECT_NEAR(slow / fast, 5.0, 0.75);
}

TEST(ControllerTest, VelocityLimitCapsThePerStepDisplacement) {
  // |a| · d_max is limited to v_max / fs (w_max / fs): at 10 Hz (= f_ref) an action of 1 is full
  // speed; at 50 Hz anything beyond 0.2 acts as 0.2, at 5 Hz the [-1, 1] range binds first.
  EXPECT_DOUBLE_EQ(Arm(10).controller.speed_limit(), 1.0);
  EXPECT_DOUBLE_EQ(Arm(50).controller.speed_limit(), 0.2);
  EXPECT_DOUBLE_EQ(Arm(5).controller.speed_limit(), 1.0);
  Arm fast(50), capped(50);
  for (int k = 0; k < 5; ++k) {
    fast.controller.step(fast.data.get(), {1.0, -0.5, 0, 0, 0, 1.0, -1});
    capped.controller.step(capped.data.get(), {0.2, -0.2, 0, 0, 0, 0.2, -1});
  }
  EXPECT_EQ(fast.pos(), capped.pos());
  EXPECT_EQ(fast.quat(), capped.quat());
}

TEST(ControllerTest, GripperActionOpensAndCloses) {
  Arm arm(20);
  for (int k = 0; k < 20; ++k) arm.controller.step(arm.data.get(), {0, 0, 0, 0, 0, 0, 1});
  EXPECT_LT(arm.controller.robot().gripper_opening(arm.data.get()), 0.002);
  for (int k = 0; k < 20; ++k) arm.controller.step(arm.data.get(), {0, 0, 0, 0, 0, 0, -1});
  EXPECT_GT(arm.controller.robot().gripper_opening(arm.data.get()), 0.078);
}

TEST(ControllerTest, ConfigRoundTripsThroughJson) {
  ControllerConfig c;
  c.max_linear_speed = 0.3;
  c.max_angular_speed = 2.0;
  c.reference_rate = 20.0;
  nlohmann::json j = c;
  ControllerConfig back = j.get<ControllerConfig>();
  EXPECT_DOUBLE_EQ(back.max_linear_speed, 0.3);
  EXPECT_DOUBLE_EQ(back.max_angular_speed, 2.0);
  EXPECT_DOUBLE_EQ(back.reference_rate, 20.0);
  EXPECT_EQ(j["type"], "delta_eef_dls_ik");
}

TEST(ControllerTest, BadReferenceRateIsAnError) {
  ModelPtr model = compile_mjcf(scene_mjcf("empty", {}), "empty");
  ControllerConfig c;
  c.reference_rate = 0;
  try {
    DeltaEeController controller(model.get(), c, 20);
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("reference_rate 0 Hz"), std::string::npos) << e.what();
  }
  c.reference_rate = std::nan("");
  EXPECT_THROW(DeltaEeController(model.get(), c, 20), Error);
}

}  // namespace
}  // namespace trajcat::sim
