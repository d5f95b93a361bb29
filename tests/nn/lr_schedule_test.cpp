#include "trajcat/nn/lr_schedule.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "trajcat/core/error.h"

namespace trajcat::nn {
namespace {

TEST(LrScheduleTest, WarmsUpLinearlyThenDecaysByCosineToTheFloor) {
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(0, 100, 10, 1.0, 0.1), 0.1);
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(9, 100, 10, 1.0, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(10, 100, 10, 1.0, 0.1), 1.0);
  EXPECT_NEAR(warmup_cosine_lr(55, 100, 10, 1.0, 0.1), 0.55, 1e-12);  // half way: the middle
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(100, 100, 10, 1.0, 0.1), 0.1);
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(500, 100, 10, 1.0, 0.1), 0.1);  // held after the end
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(0, 1, 0, 2.0, 0.0), 2.0);
  // A run shorter than its warmup ends inside it.
  EXPECT_DOUBLE_EQ(warmup_cosine_lr(19, 20, 100, 1.0, 0.1), 0.2);
}

TEST(LrScheduleTest, ImpossibleSchedulesAreRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(warmup_cosine_lr(0, 0, 0, 1.0, 0.0), Error);    // no steps
  EXPECT_THROW(warmup_cosine_lr(-1, 10, 0, 1.0, 0.0), Error);  // negative step
  EXPECT_THROW(warmup_cosine_lr(0, 10, -1, 1.0, 0.0), Error);  // negative warmup
  EXPECT_THROW(warmup_cosine_lr(0, 10, 2, 0.1, 0.2), Error);   // floor above the peak
  EXPECT_THROW(warmup_cosine_lr(0, 10, 2, 0.0, 0.0), Error);   // no rate
  EXPECT_THROW(warmup_cosine_lr(0, 10, 2, nan, 0.0), Error);
  EXPECT_THROW(warmup_cosine_lr(0, 10, 2, 1.0, -0.1), Error);
}

}  // namespace
}  // namespace trajcat::nn
