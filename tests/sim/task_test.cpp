// Success predicates on constructed states: for each task, a state that satisfies it and
// states that do not.

#include <gtest/gtest.h>

#include <cmath>

#include "trajcat/sim/env.h"

namespace trajcat::sim {
namespace {

/// Puts the free body `name` at `pos` (upright, yaw `yaw`) and forward-computes.
void put(Env& env, const std::string& name, double x, double y, double z, double yaw = 0) {
  const mjModel* m = env.model();
  int body = mj_name2id(m, mjOBJ_BODY, name.c_str());
  ASSERT_GE(body, 0) << name;
  int adr = m->jnt_qposadr[m->body_jntadr[body]];
  mjData* d = env.data();
  d->qpos[adr] = x;
  d->qpos[adr + 1] = y;
  d->qpos[adr + 2] = z;
  d->qpos[adr + 3] = std::cos(yaw / 2);
  d->qpos[adr + 4] = 0;
  d->qpos[adr + 5] = 0;
  d->qpos[adr + 6] = std::sin(yaw / 2);
  mj_forward(m, d);
}

void set_joint(Env& env, const std::string& joint, double value) {
  const mjModel* m = env.model();
  int j = mj_name2id(m, mjOBJ_JOINT, joint.c_str());
  ASSERT_GE(j, 0) << joint;
  env.data()->qpos[m->jnt_qposadr[j]] = value;
  mj_forward(m, env.data());
}

TEST(TaskTest, LiftNeedsTheCubeRaised) {
  Env env("lift");
  env.reset(0);
  EXPECT_FALSE(env.success());  // on the table
  put(env, "cube", 0.0, 0.05, 0.12);
  EXPECT_TRUE(env.success());
  put(env, "cube", 0.0, 0.05, 0.06);
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, StackNeedsRedRestingOnGreen) {
  Env env("stack");
  env.reset(0);
  EXPECT_FALSE(env.success());
  put(env, "cube_b", 0.05, 0.1, 0.025, 0.3);
  put(env, "cube_a", 0.05, 0.1, 0.025 + 0.045, 0.1);
  EXPECT_TRUE(env.success());
  put(env, "cube_a", 0.05 + 0.03, 0.1, 0.07);  // hanging over the edge
  EXPECT_FALSE(env.success());
  put(env, "cube_a", 0.05, 0.1, 0.09);  // floating above
  EXPECT_FALSE(env.success());
  put(env, "cube_a", -0.1, -0.1, 0.02);  // on the table
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, Stack3NeedsTheWholeTower) {
  Env env("stack3");
  env.reset(0);
  put(env, "cube_c", 0.0, 0.0, 0.03);
  put(env, "cube_b", 0.0, 0.0, 0.085);
  put(env, "cube_a", 0.0, 0.0, 0.13);
  EXPECT_TRUE(env.success());
  Observation obs = env.observe();
  ASSERT_EQ(obs.at("goal").size(), 6u);
  EXPECT_NEAR(obs.at("goal")[2], 0.085, 1e-6);  // where green belongs
  EXPECT_NEAR(obs.at("goal")[5], 0.13, 1e-6);   // where red belongs
  put(env, "cube_b", 0.15, 0.0, 0.025);         // green beside the tower, red on green
  put(env, "cube_a", 0.15, 0.0, 0.07);
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, PegInsertNeedsThePegDownTheHole) {
  Env env("peg-insert");
  env.reset(3);
  EXPECT_FALSE(env.success());
  Observation obs = env.observe();
  const auto& hole = obs.at("goal");  // x, y, rim height, yaw
  ASSERT_EQ(hole.size(), 4u);
  put(env, "peg", hole[0], hole[1], 0.005 + 0.04, hole[3]);  // bottom 5 mm above the table
  EXPECT_TRUE(env.success());
  put(env, "peg", hole[0], hole[1], hole[2] + 0.01 + 0.04, hole[3]);  // hovering above the rim
  EXPECT_FALSE(env.success());
  put(env, "peg", hole[0] + 0.1, hole[1], 0.04);  // beside the fixture
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, PushNeedsTheBlockInTheCircleOnTheTable) {
  Env env("push");
  env.reset(2);
  EXPECT_FALSE(env.success());
  const auto goal = env.observe().at("goal");
  put(env, "block", goal[0] + 0.01, goal[1] - 0.01, 0.02, 0.4);
  EXPECT_TRUE(env.success());
  put(env, "block", goal[0] + 0.05, goal[1], 0.02);
  EXPECT_FALSE(env.success());
  put(env, "block", goal[0], goal[1], 0.15);  // carried, not pushed
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, DrawerNeedsTheCubeInsideAndTheDrawerShut) {
  Env env("drawer");
  env.reset(5);
  EXPECT_FALSE(env.success());
  const auto goal = env.observe().at("goal");  // drawer floor centre, drawer closed
  put(env, "cube", goal[0], goal[1], goal[2]);
  EXPECT_TRUE(env.success());
  set_joint(env, "drawer", 0.1);  // open: the cube rides along but the drawer is not shut
  put(env, "cube", goal[0] - 0.1, goal[1], goal[2]);
  EXPECT_FALSE(env.success());
  set_joint(env, "drawer", 0.0);
  put(env, "cube", goal[0] - 0.3, goal[1], 0.02);  // left on the table
  EXPECT_FALSE(env.success());
}

TEST(TaskTest, RandomizationVariesAndStaysOnTheTable) {
  for (const std::string& task : task_names()) {
    Env env(task);
    std::vector<float> a = (env.reset(1), env.state());
    std::vector<float> b = (env.reset(2), env.state());
    EXPECT_NE(a, b) << task;
    for (int seed = 0; seed < 20; ++seed) {
      env.reset(seed);
      EXPECT_FALSE(env.success()) << task << " seed " << seed << " starts solved";
      for (const auto& [name, values] : env.observe()) {
        if (name.size() > 4 && name.compare(name.size() - 4, 4, "_pos") == 0 && name != "eef_pos" &&
            name != "joint_pos") {
          EXPECT_LT(std::fabs(values[0] + 0.15), 0.5) << task << " " << name;
          EXPECT_LT(std::fabs(values[1]), 0.45) << task << " " << name;
        }
      }
    }
  }
}

}  // namespace
}  // namespace trajcat::sim
