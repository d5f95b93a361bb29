// Attention masks, RMSNorm, the pre-norm transformer and sinusoidal features.
#include "trajcat/nn/attention.h"

#include <gtest/gtest.h>

#include <cmath>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/rms_norm.h"
#include "trajcat/nn/sinusoidal.h"
#include "trajcat/nn/transformer.h"

namespace trajcat::nn {
namespace {

class AttentionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    torch::manual_seed(0);
  }
};

TEST_F(AttentionTest, MaskedKeysDoNotInfluenceTheirQueries) {
  MultiHeadAttention attention(MultiHeadAttentionOptions(16, 2));
  at::Tensor x = at::randn({2, 5, 16});
  at::Tensor mask = at::ones({1, 5, 5}, at::kBool);
  mask[0][0][4] = false;  // query 0 cannot see token 4
  at::Tensor y = attention(x, mask);
  ASSERT_EQ(y.sizes(), x.sizes());
  at::Tensor x2 = x.clone();
  x2.select(1, 4).add_(at::randn({2, 16}));
  at::Tensor y2 = attention(x2, mask);
  EXPECT_TRUE(at::allclose(y.select(1, 0), y2.select(1, 0), 1e-6, 1e-6));
  EXPECT_FALSE(at::allclose(y.select(1, 1), y2.select(1, 1)));
}

TEST_F(AttentionTest, RotaryOnlyRotatesActiveTokens) {
  MultiHeadAttention attention(MultiHeadAttentionOptions(16, 2));
  at::Tensor x = at::randn({1, 3, 16});
  RotaryPositions none;
  RotaryPositions inactive;
  inactive.seconds = at::full({1, 3}, 0.5);
  inactive.active = at::zeros({1, 3}, at::kBool);
  EXPECT_TRUE(at::allclose(attention->forward(x, at::Tensor(), none),
                           attention->forward(x, at::Tensor(), inactive)));
  RotaryPositions active = inactive;
  active.active = at::ones({1, 3}, at::kBool);
  active.seconds = at::tensor({0.0f, 0.1f, 0.7f}).unsqueeze(0);
  EXPECT_FALSE(at::allclose(attention->forward(x, at::Tensor(), none),
                            attention->forward(x, at::Tensor(), active)));
}

TEST_F(AttentionTest, BadShapesThrowTrajcatError) {
  MultiHeadAttention attention(MultiHeadAttentionOptions(16, 2));
  EXPECT_THROW(attention(at::randn({2, 5, 8})), Error);
  EXPECT_THROW(attention(at::randn({2, 5, 16}), at::ones({1, 5, 4}, at::kBool)), Error);
  EXPECT_THROW(attention(at::randn({2, 5, 16}), at::ones({3, 5, 5}, at::kBool)), Error);
  EXPECT_THROW(attention(at::randn({2, 5, 16}), at::ones({1, 5, 5})), Error);  // not bool
  EXPECT_THROW(MultiHeadAttention(MultiHeadAttentionOptions(15, 2)), Error);
}

TEST_F(AttentionTest, RmsNormGivesUnitRms) {
  RMSNorm norm(8);
  at::Tensor y = norm(at::randn({4, 3, 8}) * 5 + 1);
  EXPECT_TRUE(at::allclose(y.pow(2).mean(-1), at::ones({4, 3}), 1e-4, 1e-4));
  EXPECT_THROW(norm(at::randn({4, 7})), Error);
}

TEST_F(AttentionTest, TransformerKeepsShapeAndTrains) {
  Transformer transformer(TransformerOptions(16, 2, 2));
  at::Tensor x = at::randn({3, 6, 16});
  at::Tensor y = transformer(x);
  ASSERT_EQ(y.sizes(), x.sizes());
  y.pow(2).mean().backward();
  int64_t with_grad = 0;
  for (const auto& p : transformer->parameters()) with_grad += p.grad().defined() ? 1 : 0;
  EXPECT_EQ(with_grad, static_cast<int64_t>(transformer->parameters().size()));
  EXPECT_THROW(Transformer(TransformerOptions(16, 2, 0)), Error);
}

TEST_F(AttentionTest, SinusoidalFeaturesUseLogSpacedPeriods) {
  at::Tensor v = at::tensor({0.0, 0.25, 1.0}, at::kDouble);
  at::Tensor f = sinusoidal_features(v, 3, 1.0, 4.0);  // periods 4, 2, 1
  ASSERT_EQ(f.sizes(), (at::IntArrayRef{3, 6}));
  EXPECT_NEAR(f[1][0].item<double>(), std::sin(2 * M_PI * 0.25 / 4), 1e-12);
  EXPECT_NEAR(f[1][1].item<double>(), std::sin(2 * M_PI * 0.25 / 2), 1e-12);
  EXPECT_NEAR(f[1][2].item<double>(), 1.0, 1e-12);
  EXPECT_NEAR(f[2][5].item<double>(), 1.0, 1e-12);  // cos(2π · 1 / 1)
  SinusoidalEmbedding embed(SinusoidalEmbeddingOptions(4, 10));
  EXPECT_EQ(embed(at::rand({2, 7})).sizes(), (at::IntArrayRef{2, 7, 10}));
  EXPECT_THROW(sinusoidal_features(v, 0, 1.0, 2.0), Error);
  EXPECT_THROW(sinusoidal_features(v, 2, 3.0, 2.0), Error);
}

}  // namespace
}  // namespace trajcat::nn
