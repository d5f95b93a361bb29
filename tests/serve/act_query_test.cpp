// Request validation: every way a request can be wrong is refused with a message that names
// the field; a good request passes.

#include "trajcat/serve/act_query.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support/test_support.h"

namespace trajcat::serve {
namespace {

using ::trajcat::testing::error_of;

policy::PolicyConfig config() {
  policy::PolicyConfig c;
  c.obs = {{"eef_pos", 3}, {"gripper", 1}};
  c.tasks = {"lift"};
  c.action_dim = 7;
  c.window_s = 1.0;
  c.rates = {10};
  return c;
}

ActQuery good() {
  ActQuery q;
  q.observation = {{"eef_pos", {0.1f, 0.2f, 0.3f}}, {"gripper", {0.0f}}};
  q.observation_time_s = 100.0;
  q.control_rate_hz = 50;
  for (int k = 1; k < 50; ++k) q.times_s.push_back(100.0 + k / 50.0);
  return q;
}

std::string refusal(const ActQuery& q, const policy::PolicyConfig& c = config()) {
  return error_of([&] { validate_query(q, c, ServeLimits{}); });
}

TEST(ActQuery, GoodRequestPasses) {
  EXPECT_EQ(refusal(good()), "");
  ActQuery q = good();
  q.task = "lift";
  EXPECT_EQ(refusal(q), "");
  q.times_s = {100.0, 101.0};  // both ends of the window
  EXPECT_EQ(refusal(q), "");
}

TEST(ActQuery, ObservationProblemsNameTheStream) {
  ActQuery q = good();
  q.observation.erase("gripper");
  EXPECT_NE(refusal(q).find("observation.gripper: missing"), std::string::npos) << refusal(q);
  q = good();
  q.observation["eef_pos"] = {1, 2};
  EXPECT_NE(refusal(q).find("observation.eef_pos: 2 values, expected 3"), std::string::npos);
  q = good();
  q.observation["eef_pos"][1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(refusal(q).find("observation.eef_pos[1]"), std::string::npos);
  q = good();
  q.observation["eef_pos"][2] = std::numeric_limits<float>::infinity();
  EXPECT_NE(refusal(q).find("observation.eef_pos[2]"), std::string::npos);
  q = good();
  q.observation["cube_pos"] = {0, 0, 0};
  EXPECT_NE(refusal(q).find("observation.cube_pos: unknown stream"), std::string::npos);
}

TEST(ActQuery, TaskAndRate) {
  ActQuery q = good();
  q.task = "stack";
  EXPECT_NE(refusal(q).find("task: 'stack'"), std::string::npos);
  policy::PolicyConfig two = config();
  two.tasks = {"lift", "stack"};
  q.task = "";
  EXPECT_NE(refusal(q, two).find("task: ''"), std::string::npos);  // ambiguous
  q.task = "stack";
  EXPECT_EQ(refusal(q, two), "");
  for (double fs : {0.0, -5.0, std::nan(""), std::numeric_limits<double>::infinity(), 1e6}) {
    q = good();
    q.control_rate_hz = fs;
    EXPECT_NE(refusal(q).find("control_rate_hz"), std::string::npos) << fs;
  }
}

TEST(ActQuery, TimesMustLieInTheWindowInOrder) {
  ActQuery q = good();
  q.times_s.clear();
  EXPECT_NE(refusal(q).find("times_s: no action times"), std::string::npos);
  q = good();
  q.times_s[3] = 99.5;  // before the observation
  EXPECT_NE(refusal(q).find("times_s[3]"), std::string::npos);
  q = good();
  q.times_s.back() = 101.5;  // past the 1 s window
  EXPECT_NE(refusal(q).find("times_s[48]"), std::string::npos);
  q = good();
  std::swap(q.times_s[4], q.times_s[5]);
  EXPECT_NE(refusal(q).find("times_s[5]"), std::string::npos);
  q = good();
  q.times_s[0] = std::nan("");
  EXPECT_NE(refusal(q).find("times_s[0]"), std::string::npos);
  q = good();
  q.observation_time_s = std::numeric_limits<double>::infinity();
  EXPECT_NE(refusal(q).find("observation_time_s"), std::string::npos);
  q = good();
  q.times_s.assign(5000, 100.5);
  EXPECT_NE(refusal(q).find("times_s: 5000 times (at most 4096)"), std::string::npos);
}

TEST(ActQuery, TimesForCount) {
  const ServeLimits limits;
  const std::vector<double> t = times_for_count(4, 10.0, 0.0, 20.0, limits);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[0], 10.0);
  EXPECT_DOUBLE_EQ(t[3], 10.15);
  EXPECT_DOUBLE_EQ(times_for_count(2, 10.0, 10.5, 20.0, limits)[1], 10.55);
  EXPECT_NE(error_of([&] { times_for_count(0, 0, 0, 20, limits); }).find("count: 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { times_for_count(5000, 0, 0, 20, limits); }).find("count: 5000"),
            std::string::npos);
  EXPECT_NE(error_of([&] { times_for_count(2, 0, 0, -1, limits); }).find("control_rate_hz"),
            std::string::npos);
}

}  // namespace
}  // namespace trajcat::serve
