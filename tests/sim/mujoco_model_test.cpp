// MuJoCo handles: MJCF compile errors and MuJoCo's own errors and warnings surface as
// trajcat::Error instead of exiting the process.

#include "trajcat/sim/mujoco_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "trajcat/core/error.h"
#include "trajcat/sim/robot.h"
#include "trajcat/sim/scene_mjcf.h"

namespace trajcat::sim {
namespace {

TEST(MujocoModelTest, CompilesTheRobotScene) {
  ModelPtr model = compile_mjcf(scene_mjcf("empty", {}), "empty");
  ASSERT_NE(model, nullptr);
  EXPECT_DOUBLE_EQ(model->opt.timestep, kPhysicsTimestep);
  EXPECT_EQ(model->nu, kArmDof + 2);  // joint position actuators + two fingers
  EXPECT_EQ(model->nmesh, 0);         // primitives only
  RobotIndex robot(model.get());
  for (int i = 0; i < kArmDof; ++i) {
    EXPECT_EQ(model->actuator_trntype[robot.actuator[i]], mjTRN_JOINT);
    EXPECT_GT(model->actuator_gainprm[robot.actuator[i] * mjNGAIN], 0);  // position servo
  }
}

TEST(MujocoModelTest, BadMjcfIsAnErrorNamingTheModel) {
  try {
    compile_mjcf("<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>", "broken");
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("MJCF 'broken'"), std::string::npos) << e.what();
  }
}

TEST(MujocoModelTest, MissingNameIsAnError) {
  ModelPtr model = compile_mjcf(scene_mjcf("empty", {}), "empty");
  try {
    require_id(model.get(), mjOBJ_SITE, "no_such_site");
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("site named 'no_such_site'"), std::string::npos);
  }
}

TEST(MujocoModelTest, MujocoWarningThrowsInsteadOfResetting) {
  ModelPtr model = compile_mjcf(scene_mjcf("empty", {}), "empty");
  DataPtr data = make_data(model.get());
  data->qpos[0] = std::numeric_limits<double>::quiet_NaN();
  try {
    mj_step(model.get(), data.get());
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("MuJoCo warning"), std::string::npos) << e.what();
  }
  // The data is usable again after a reset.
  mj_resetData(model.get(), data.get());
  EXPECT_NO_THROW(mj_step(model.get(), data.get()));
}

TEST(MujocoModelTest, MujocoErrorThrowsInsteadOfExiting) {
  install_mujoco_error_handlers();
  EXPECT_THROW(mju_error("synthetic failure"), Error);
}

}  // namespace
}  // namespace trajcat::sim
