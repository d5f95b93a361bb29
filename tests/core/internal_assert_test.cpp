// Armed here whatever the build type, so the Release test suite checks the macro too.
#ifndef TRAJCAT_ARM_ASSERTS
#define TRAJCAT_ARM_ASSERTS
#endif
#include "trajcat/core/internal_assert.h"

#include <gtest/gtest.h>

namespace trajcat {
namespace {

int checked_index(int i, int size) {
  TRAJCAT_ASSERT(i >= 0 && i < size);
  return i;
}

TEST(InternalAssertTest, HoldingInvariantCostsNothingVisible) { EXPECT_EQ(checked_index(2, 3), 2); }

TEST(InternalAssertDeathTest, BrokenInvariantAbortsNamingConditionAndPlace) {
  EXPECT_DEATH(checked_index(3, 3),
               "trajcat: internal error: assertion 'i >= 0 && i < size' failed at "
               ".*internal_assert_test.cpp:[0-9]+");
}

}  // namespace
}  // namespace trajcat
