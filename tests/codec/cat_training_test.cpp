// End to end: the tiny CAT model learns smooth multi-rate trajectories (data, training and
// reference points in cat_training_support.h). The default-config variant, 20 s more, is in
// cat_training_longtest.cpp.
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

}  // namespace
}  // namespace trajcat::codec
