// Rate-free units for delta action dimensions: delta dims × fs on the way in, ÷ fs on the way
// out, other kinds untouched; the same motion at two rates has the same values; JSON round trip
// and validation.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/data/rate_units.h"
#include "trajcat/data/resample.h"

namespace trajcat::data {
namespace {

using K = ActionKind;

TEST(RateUnitsTest, ScalesDeltaDimensionsOnlyAndInverts) {
  const RateUnits units = RateUnits::per_second({K::kDelta, K::kAbsolute, K::kGripper}, 3);
  EXPECT_FALSE(units.identity());
  float v[6] = {0.1f, 0.5f, 1.0f, -0.2f, 0.25f, -1.0f};
  units.to_rate_free(v, 2, 3, 20.0);
  EXPECT_FLOAT_EQ(v[0], 2.0f);
  EXPECT_FLOAT_EQ(v[1], 0.5f);
  EXPECT_FLOAT_EQ(v[2], 1.0f);
  EXPECT_FLOAT_EQ(v[3], -4.0f);
  EXPECT_FLOAT_EQ(v[5], -1.0f);
  units.from_rate_free(v, 2, 3, 20.0);
  EXPECT_FLOAT_EQ(v[0], 0.1f);
  EXPECT_FLOAT_EQ(v[3], -0.2f);
  EXPECT_THROW(units.to_rate_free(v, 2, 3, 0.0), Error);       // impossible rate
  EXPECT_THROW(units.to_rate_free(v, 3, 2, 20.0), Error);      // wrong dimension
  EXPECT_THROW(RateUnits::per_second({K::kDelta}, 3), Error);  // kinds vs dimensions
}

TEST(RateUnitsTest, IdentityWithoutDeltaDimensions) {
  EXPECT_TRUE(RateUnits().identity());
  EXPECT_TRUE(RateUnits::per_second({}, 4).identity());
  EXPECT_TRUE(RateUnits::per_second({K::kAbsolute, K::kGripper}, 2).identity());
  float v[2] = {0.3f, -0.7f};
  RateUnits().to_rate_free(v, 1, 2, 50.0);  // any dimension, unchanged
  EXPECT_FLOAT_EQ(v[0], 0.3f);
  EXPECT_FLOAT_EQ(v[1], -0.7f);
}

TEST(RateUnitsTest, TheSameMotionHasTheSameValuesAtEveryRate) {
  // A constant velocity of 0.4 units/s recorded as per-step deltas at 10 Hz, resampled to 50 Hz
  // (delta-aware): 0.04 and 0.008 per step, both 0.4 per second.
  Episode e;
  e.fs = 10.0;
  e.action_kinds = {K::kDelta};
  e.actions = Array2f(30, 1);
  for (int64_t t = 0; t < 30; ++t) e.actions.at(t, 0) = 0.04f;
  const RateUnits units = RateUnits::per_second(e.action_kinds, 1);
  const Episode slow = units.to_rate_free(e);
  const Episode fast = units.to_rate_free(resample(e, 50.0));
  EXPECT_NEAR(slow.actions.at(5, 0), 0.4f, 1e-6);
  for (int64_t t = 0; t + 1 < fast.num_frames(); ++t) {
    EXPECT_NEAR(fast.actions.at(t, 0), 0.4f, 1e-5) << t;
  }
}

TEST(RateUnitsTest, JsonRoundTripAndValidation) {
  const RateUnits units = RateUnits::per_second({K::kDelta, K::kGripper}, 2);
  const RateUnits back = RateUnits::from_json(units.to_json());
  EXPECT_EQ(back.per_second_dims(), (std::vector<bool>{true, false}));
  nlohmann::json j = units.to_json();
  j["per_second"] = {true, 3};
  EXPECT_THROW(RateUnits::from_json(j), Error);
  j = units.to_json();
  j["format"] = "trajcat.normalizer";
  EXPECT_THROW(RateUnits::from_json(j), Error);
  j = units.to_json();
  j["version"] = 2;
  EXPECT_THROW(RateUnits::from_json(j), Error);
  EXPECT_THROW(RateUnits::from_json(nlohmann::json::array()), Error);
}

}  // namespace
}  // namespace trajcat::data
