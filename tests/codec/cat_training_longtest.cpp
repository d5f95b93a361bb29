// Label "long" (`ctest -L long`, about 50 s each on the 2 cores): the tiny CAT model learns
// smooth multi-rate trajectories end to end, with the trainer's latent_norm = none and with the
// paper's rms latents (data, training and reference points in cat_training_support.h). The unit
// suite's evidence that training learns is CatRangeTrainingTest (the trainer on real windows).
#include <gtest/gtest.h>

#include "cat_training_support.h"

namespace trajcat::codec {
namespace {

// Unnormalized latents with the default cosine regularizer (λ = 0.1): 12 free numbers per
// chunk. Below 0.4× the best straight line (≈ 0.012) the latents must carry curvature, which
// a model that only learned offsets and slopes cannot reach.
TEST(CatTrainingTest, TinyModelLearnsSmoothMultiRateTrajectories) {
  CatConfig config = tiny_config();
  config.latent_norm = LatentNorm::kNone;
  Result r = train_and_validate(config, 7);
  EXPECT_LT(r.mse, 0.4 * r.line_mse);
}

// The paper's configuration (unit-RMS latents) has 8 free numbers per chunk here, fewer than a
// quadratic per dimension needs; it still has to beat the best straight line clearly.
TEST(CatTrainingTest, DefaultRmsLatentsBeatTheBestStraightLine) {
  Result r = train_and_validate(tiny_config(), 7);
  EXPECT_LT(r.mse, 0.85 * r.line_mse);
}

}  // namespace
}  // namespace trajcat::codec
