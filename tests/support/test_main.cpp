// main of every test executable: tunes malloc as the trajcat programs do
// (core/malloc_tuning.h), so the tests that train run the allocator the CLI runs, then runs
// GoogleTest.
#include <gtest/gtest.h>

#include "trajcat/core/malloc_tuning.h"

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
