#include "trajcat/data/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

/// Piecewise-linear signal with knots at multiples of 0.2 s, which lie on the 10/20/30/45/50 Hz
/// grids.
double signal(double t) {
  const std::vector<double> knot_t = {0.0, 0.4, 1.0, 1.6, 2.0, 10.0};
  const std::vector<double> knot_v = {0.0, 1.0, -0.5, 2.0, 2.0, 3.0};
  for (size_t i = 0; i + 1 < knot_t.size(); ++i) {
    if (t <= knot_t[i + 1]) {
      double f = (t - knot_t[i]) / (knot_t[i + 1] - knot_t[i]);
      return knot_v[i] + f * (knot_v[i + 1] - knot_v[i]);
    }
  }
  return knot_v.back();
}

/// Velocity of the delta dimension: piecewise constant, switching on the 0.2 s grid.
double velocity(double t) { return t < 0.4 ? 1.0 : t < 1.0 ? -2.0 : t < 1.6 ? 0.5 : 3.0; }

Episode make_episode(double fs, int64_t T) {
  Episode e;
  e.fs = fs;
  e.source = "synthetic.h5";
  e.index = 3;
  e.actions = Array2f(T, 3);
  e.action_kinds = {ActionKind::kAbsolute, ActionKind::kGripper, ActionKind::kDelta};
  Array2f obs(T, 2);
  for (int64_t t = 0; t < T; ++t) {
    double time = static_cast<double>(t) / fs;
    e.actions.at(t, 0) = static_cast<float>(signal(time));
    e.actions.at(t, 1) = (time >= 0.6 - 1e-9 && time < 1.4 - 1e-9) ? 1.0f : 0.0f;
    e.actions.at(t, 2) = static_cast<float>(velocity(time) / fs);
    obs.at(t, 0) = static_cast<float>(signal(time));
    obs.at(t, 1) = static_cast<float>(2.0 * signal(time) - 1.0);
  }
  e.observations["state"] = obs;
  return e;
}

struct RatePair {
  double from;
  double to;
};

class ResampleRatesTest : public ::testing::TestWithParam<RatePair> {};

TEST_P(ResampleRatesTest, AbsoluteAndObservationsExactOnPiecewiseLinear) {
  const auto [from, to] = GetParam();
  for (int64_t T : {static_cast<int64_t>(std::lround(2 * from)) + 1,
                    static_cast<int64_t>(std::lround(2 * from)) - 1}) {
    Episode src = make_episode(from, T);
    Episode out = resample(src, to);
    EXPECT_EQ(out.fs, to);
    const int64_t expected_rows = static_cast<int64_t>(std::floor((T - 1) / from * to + 1e-9)) + 1;
    ASSERT_EQ(out.num_frames(), expected_rows);
    ASSERT_EQ(out.observations.at("state").rows, expected_rows);
    EXPECT_LE((out.num_frames() - 1) / to, (T - 1) / from + 1e-12);
    for (int64_t k = 0; k < out.num_frames(); ++k) {
      double time = k / to;
      EXPECT_NEAR(out.actions.at(k, 0), signal(time), 1e-5) << "k=" << k;
      EXPECT_NEAR(out.observations.at("state").at(k, 0), signal(time), 1e-5) << "k=" << k;
      EXPECT_NEAR(out.observations.at("state").at(k, 1), 2 * signal(time) - 1, 1e-5);
    }
  }
}

TEST_P(ResampleRatesTest, GripperHoldsSourceValuesAndSwitchesOnTime) {
  const auto [from, to] = GetParam();
  Episode src = make_episode(from, static_cast<int64_t>(std::lround(2 * from)) + 1);
  Episode out = resample(src, to);
  std::set<float> source_values;
  for (int64_t t = 0; t < src.num_frames(); ++t) source_values.insert(src.actions.at(t, 1));
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    double time = k / to;
    EXPECT_TRUE(source_values.count(out.actions.at(k, 1))) << "k=" << k;
    // Latest source step at or before `time`: the switch steps lie on the 0.2 s grid.
    float expected = (time >= 0.6 - 1e-9 && time < 1.4 - 1e-9) ? 1.0f : 0.0f;
    EXPECT_EQ(out.actions.at(k, 1), expected) << "k=" << k << " time=" << time;
  }
}

TEST_P(ResampleRatesTest, DeltaPreservesMotionAndTrajectory) {
  const auto [from, to] = GetParam();
  for (int64_t T : {static_cast<int64_t>(std::lround(2 * from)) + 1,
                    static_cast<int64_t>(std::lround(2 * from)) - 1}) {
    Episode src = make_episode(from, T);
    // Add per-step noise so the test does not rely on smooth input.
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> noise(-0.01f, 0.01f);
    for (int64_t t = 0; t < T; ++t) src.actions.at(t, 2) += noise(rng);
    std::vector<double> P(static_cast<size_t>(T + 1), 0.0);
    for (int64_t t = 0; t < T; ++t) P[t + 1] = P[t] + src.actions.at(t, 2);

    Episode out = resample(src, to);
    double total = 0;
    for (int64_t k = 0; k < out.num_frames(); ++k) {
      // Integrated output position at time k / to; where that is a source step, compare.
      double source_step = k * from / to;
      if (std::abs(source_step - std::round(source_step)) < 1e-9) {
        EXPECT_NEAR(total, P[static_cast<size_t>(std::lround(source_step))], 1e-5) << "k=" << k;
      }
      total += out.actions.at(k, 2);
    }
    EXPECT_NEAR(total, P.back(), 1e-4 * std::max(1.0, std::abs(P.back())));
  }
}

TEST_P(ResampleRatesTest, DeltaExactOnPiecewiseConstantVelocity) {
  const auto [from, to] = GetParam();
  Episode src = make_episode(from, static_cast<int64_t>(std::lround(2 * from)) + 1);
  Episode out = resample(src, to);
  // Away from the last step, a constant velocity v gives v / to per output step.
  for (int64_t k = 0; k + 1 < out.num_frames(); ++k) {
    double t0 = k / to, t1 = (k + 1) / to;
    // Skip output steps that straddle a velocity change.
    if (velocity(t0) != velocity(t1 - 1e-9)) continue;
    EXPECT_NEAR(out.actions.at(k, 2), velocity(t0) / to, 1e-5) << "k=" << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Rates, ResampleRatesTest,
                         ::testing::Values(RatePair{30, 10}, RatePair{10, 30}, RatePair{30, 45},
                                           RatePair{20, 50}, RatePair{50, 20}, RatePair{45, 30}),
                         [](const auto& info) {
                           return std::to_string(static_cast<int>(info.param.from)) + "to" +
                                  std::to_string(static_cast<int>(info.param.to));
                         });

TEST(ResampleTest, SameRateIsIdentity) {
  Episode src = make_episode(30, 61);
  Episode out = resample(src, 30.0);
  EXPECT_EQ(out.actions.values, src.actions.values);
  EXPECT_EQ(out.observations.at("state").values, src.observations.at("state").values);
  EXPECT_EQ(out.fs, 30.0);
}

TEST(ResampleTest, LastDeltaStepCarriesRemainingMotion) {
  // 10 -> 30 Hz over 1 s: 11 source steps cover [0, 1.1 s] of motion, 31 output rows span
  // [0, 1 s]; the last row carries the motion from 1.0 s to 1.1 s.
  Episode src;
  src.fs = 10;
  src.actions = Array2f(11, 1, 0.1f);
  src.action_kinds = {ActionKind::kDelta};
  Episode out = resample(src, 30);
  ASSERT_EQ(out.num_frames(), 31);
  for (int64_t k = 0; k < 30; ++k) EXPECT_NEAR(out.actions.at(k, 0), 0.1f / 3, 1e-6);
  EXPECT_NEAR(out.actions.at(30, 0), 0.1f, 1e-6);
}

TEST(ResampleTest, SingleFrame) {
  Episode src = make_episode(30, 1);
  Episode out = resample(src, 10);
  ASSERT_EQ(out.num_frames(), 1);
  EXPECT_EQ(out.actions.values, src.actions.values);
}

TEST(ResampleTest, NonIntegerRates) {
  Episode src = make_episode(50, 101);
  Episode out = resample(src, 16.7);
  EXPECT_EQ(out.num_frames(), resampled_length(101, 50, 16.7));
  EXPECT_EQ(out.num_frames(), 34);  // floor(2.0 * 16.7) + 1
  Episode back = resample(out, 50);
  double a = 0, b = 0;
  for (int64_t t = 0; t < src.num_frames(); ++t) a += src.actions.at(t, 2);
  for (int64_t t = 0; t < back.num_frames(); ++t) b += back.actions.at(t, 2);
  EXPECT_NEAR(a, b, 1e-4 * std::abs(a));
}

TEST(ResampleTest, BadRatesAreErrors) {
  Episode src = make_episode(30, 31);
  for (double bad : {0.0, -10.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    try {
      resample(src, bad);
      ADD_FAILURE() << "no error for target rate " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("target rate"), std::string::npos) << e.what();
    }
  }
  src.fs = 0;
  try {
    resample(src, 10);
    ADD_FAILURE() << "no error for source rate 0";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("synthetic.h5 episode 3"), std::string::npos) << e.what();
  }
}

TEST(ResampleTest, DatasetMixedRates) {
  Dataset d;
  d.format = "test";
  d.episodes = {make_episode(10, 21), make_episode(30, 61), make_episode(50, 101)};
  Dataset out = resample(d, 20);
  ASSERT_EQ(out.episodes.size(), 3u);
  EXPECT_EQ(out.rates(), std::vector<double>{20.0});
  for (const auto& e : out.episodes) EXPECT_EQ(e.num_frames(), 41);
  EXPECT_EQ(out.format, "test");
}

}  // namespace
}  // namespace trajcat::data
