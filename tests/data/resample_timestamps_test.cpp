// resample() of episodes with irregular timestamps (a jittered 1 kHz log) against the analytic
// signals the log was sampled from.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "support/jittered_log.h"
#include "trajcat/core/error.h"
#include "trajcat/data/resample.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {
namespace {

using testing::jittered_times;
using testing::knots_on;
using testing::PiecewiseLinear;

/// A jittered log: dim 0 absolute x(τ), dim 1 gripper (closed on [0.5 s, 1.3 s)), dim 2 delta
/// increments of the position P(τ) over each step (the last step lasts one nominal step),
/// observation "state" = 2 x(τ) − 1. x and P are piecewise linear with knots on the log's times.
struct JitteredLog {
  Episode episode;
  PiecewiseLinear x, P;
  std::vector<double> tau;  ///< times relative to the first step, size T + 1 (end appended)

  explicit JitteredLog(int64_t T) {
    std::vector<double> times = jittered_times(T);
    episode.timestamps = times;
    episode.fs = nominal_rate(times);
    episode.source = "jittered.csv";
    episode.actions = Array2f(T, 3);
    episode.action_kinds = {ActionKind::kAbsolute, ActionKind::kGripper, ActionKind::kDelta};
    for (double t : times) tau.push_back(t - times[0]);
    tau.push_back(tau.back() + 1.0 / episode.fs);
    x = knots_on(times, 40, 0.0, 1);
    P = knots_on(times, 25, tau.back(), 2);
    Array2f state(T, 1);
    for (int64_t t = 0; t < T; ++t) {
      const double s = tau[static_cast<size_t>(t)];
      episode.actions.at(t, 0) = static_cast<float>(x(s));
      episode.actions.at(t, 1) = s >= 0.5 && s < 1.3 ? 1.0f : 0.0f;
      episode.actions.at(t, 2) = static_cast<float>(P(tau[static_cast<size_t>(t + 1)]) - P(s));
      state.at(t, 0) = static_cast<float>(2 * x(s) - 1);
    }
    episode.observations["state"] = state;
    episode.validate();
  }
};

class ResampleTimestampsTest : public ::testing::TestWithParam<double> {};

TEST_P(ResampleTimestampsTest, UniformGridSpansTheLog) {
  JitteredLog log(2000);
  const double to = GetParam();
  Episode out = resample(log.episode, to);
  EXPECT_EQ(out.fs, to);
  EXPECT_FALSE(out.has_timestamps());
  const double span = log.tau[1999];
  const int64_t rows = static_cast<int64_t>(std::floor(span * to + 1e-9)) + 1;
  EXPECT_EQ(out.num_frames(), rows);
  EXPECT_EQ(resampled_length(log.episode, to), rows);
  EXPECT_EQ(out.observations.at("state").rows, rows);
}

TEST_P(ResampleTimestampsTest, AbsoluteAndObservationsExactOnPiecewiseLinear) {
  JitteredLog log(2000);
  const double to = GetParam();
  Episode out = resample(log.episode, to);
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    const double s = k / to;
    ASSERT_NEAR(out.actions.at(k, 0), log.x(s), 2e-6) << "k=" << k;
    ASSERT_NEAR(out.observations.at("state").at(k, 0), 2 * log.x(s) - 1, 4e-6) << "k=" << k;
  }
}

TEST_P(ResampleTimestampsTest, GripperHoldsTheLatestStep) {
  JitteredLog log(2000);
  const double to = GetParam();
  Episode out = resample(log.episode, to);
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    const double s = k / to;
    size_t latest = 0;  // latest source step at or before s
    while (latest + 1 < 2000 && log.tau[latest + 1] <= s + 1e-12) ++latest;
    ASSERT_EQ(out.actions.at(k, 1), log.episode.actions.at(static_cast<int64_t>(latest), 1))
        << "k=" << k;
  }
}

TEST_P(ResampleTimestampsTest, DeltaExactOnPiecewiseLinearPositionAndSumPreserved) {
  JitteredLog log(2000);
  const double to = GetParam();
  Episode out = resample(log.episode, to);
  double position = 0.0;  // integrated output = P(k / to) − P(0)
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    ASSERT_NEAR(position, log.P(k / to) - log.P(0), 2e-6) << "k=" << k;
    position += out.actions.at(k, 2);
  }
  double source_total = 0.0;
  for (int64_t t = 0; t < 2000; ++t) source_total += log.episode.actions.at(t, 2);
  EXPECT_NEAR(position, source_total, 1e-6);
  EXPECT_NEAR(position, log.P(log.tau.back()) - log.P(0), 2e-6);
  // Per output step inside one linear piece of P: the slope times the output step.
  int checked = 0;
  for (int64_t k = 0; k + 1 < out.num_frames(); ++k) {
    const double a = k / to, b = (k + 1) / to;
    auto piece = [&](double s) {
      return std::upper_bound(log.P.knot_t.begin(), log.P.knot_t.end(), s) - log.P.knot_t.begin();
    };
    if (piece(a) != piece(b - 1e-12)) continue;
    ASSERT_NEAR(out.actions.at(k, 2), log.P(b) - log.P(a), 1e-6) << "k=" << k;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

INSTANTIATE_TEST_SUITE_P(Rates, ResampleTimestampsTest,
                         ::testing::Values(50.0, 333.3, 1000.0, 2500.0), [](const auto& info) {
                           return std::to_string(static_cast<int>(info.param)) + "Hz";
                         });

TEST(ResampleTimestampsTest, NominalRateGridRemovesTheJitter) {
  JitteredLog log(500);
  Episode out = resample(log.episode, log.episode.fs);  // same rate: still put on the grid
  EXPECT_FALSE(out.has_timestamps());
  EXPECT_EQ(out.fs, log.episode.fs);
  for (int64_t k = 0; k < out.num_frames(); ++k) {
    ASSERT_NEAR(out.actions.at(k, 0), log.x(k / out.fs), 2e-6);
  }
  Dataset ds;
  ds.episodes = {log.episode};
  EXPECT_EQ(resample(ds, 50).episodes[0].num_frames(), resampled_length(log.episode, 50));
}

TEST(ResampleTimestampsTest, OutputTimesOnSourceTimesSnapExactly) {
  // Regular 10 ms steps except one 20 ms gap: the 100 Hz grid hits every source time.
  Episode e;
  e.fs = 100;
  e.timestamps = {0.0, 0.01, 0.02, 0.04, 0.05, 0.06};
  e.actions = Array2f(6, 1);
  for (int64_t t = 0; t < 6; ++t) e.actions.at(t, 0) = static_cast<float>(t * t);
  Episode out = resample(e, 100);
  ASSERT_EQ(out.num_frames(), 7);
  const std::vector<float> expected = {0, 1, 4, 6.5f, 9, 16, 25};  // 0.03 s: halfway 4 → 9
  for (int64_t k = 0; k < 7; ++k) EXPECT_EQ(out.actions.at(k, 0), expected[static_cast<size_t>(k)]);
}

TEST(ResampleTimestampsTest, BadTimestampsAreErrorsNamingTheStep) {
  Episode e;
  e.fs = 100;
  e.source = "log.csv";
  e.index = 4;
  e.actions = Array2f(3, 1);
  e.timestamps = {0.0, 0.01, 0.01};
  try {
    resample(e, 50);
    ADD_FAILURE() << "no error";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("log.csv episode 4: timestamp at step 2"),
              std::string::npos)
        << err.what();
  }
  e.timestamps = {0.0, 0.01};
  EXPECT_THROW(resample(e, 50), Error);  // 2 timestamps for 3 frames
}

}  // namespace
}  // namespace trajcat::data
