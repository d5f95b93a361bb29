// Label "long": the rms-latent variant of cat_training_test.cpp (about 20 s), run with
// `ctest -L long`. The trainer's recipe uses latent_norm = none (the unit test); rms stays a
// paper option.
#include <gtest/gtest.h>

#include "cat_training_support.h"

namespace trajcat::codec {
namespace {

// The default configuration (unit-RMS latents) has 8 free numbers per chunk here, fewer than a
// quadratic per dimension needs; it still has to beat the best straight line clearly.
TEST(CatTrainingTest, DefaultRmsLatentsBeatTheBestStraightLine) {
  Result r = train_and_validate(tiny_config(), 7);
  EXPECT_LT(r.mse, 0.85 * r.line_mse);
}

}  // namespace
}  // namespace trajcat::codec
