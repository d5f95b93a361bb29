// Attention masks, RMSNorm, the pre-norm transformer and sinusoidal features.
#include "trajcat/nn/attention.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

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

// The batched path (one rotary table, additive mask bias, bmm) against the textbook formula
// softmax(rot(q)·rot(k)ᵀ/√h + mask) v written out per head with the module's own weights.
TEST_F(AttentionTest, PreparedPathMatchesTheTextbookFormula) {
  const int64_t B = 3, L = 6, d = 16, H = 2, h = d / H;
  MultiHeadAttention attention(MultiHeadAttentionOptions(d, H));
  at::Tensor x = at::randn({B, L, d});
  at::Tensor mask = at::rand({B, L, L}) > 0.3;
  mask.select(2, 0).fill_(true);  // every query sees at least one key
  RotaryPositions rotary;
  rotary.seconds = at::rand({B, L});
  rotary.active = at::rand({1, L}) > 0.5;
  auto params = attention->named_parameters();
  at::Tensor qkv = at::linear(x, params["qkv.weight"], params["qkv.bias"]);
  at::Tensor angles = frope_angles(rotary, h, at::kFloat);
  std::vector<at::Tensor> heads;
  for (int64_t i = 0; i < H; ++i) {
    auto part = [&](int64_t which) { return qkv.narrow(2, which * d + i * h, h).unsqueeze(1); };
    at::Tensor q = apply_rotation(part(0), angles), k = apply_rotation(part(1), angles);
    at::Tensor s = at::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(h));
    s = s.masked_fill(mask.logical_not().unsqueeze(1), -INFINITY);
    heads.push_back(at::matmul(at::softmax(s, -1), part(2)).squeeze(1));
  }
  at::Tensor expected = at::linear(at::cat(heads, -1), params["out.weight"], params["out.bias"]);
  EXPECT_TRUE(at::allclose(attention->forward(x, mask, rotary), expected, 1e-5, 1e-6));
  // A precomputed table and a [1, L, L] mask give the same as computing them inside.
  RotaryPositions with_table = rotary;
  with_table.table = rotary_table(rotary, h, at::kFloat);
  at::Tensor shared = mask.narrow(0, 0, 1);
  EXPECT_TRUE(at::allclose(attention->forward(x, shared, with_table),
                           attention->forward(x, shared.expand({B, L, L}).clone(), rotary), 1e-6,
                           1e-7));
  // Without a mask or rotary (the policy's path).
  heads.clear();
  for (int64_t i = 0; i < H; ++i) {
    auto part = [&](int64_t which) { return qkv.narrow(2, which * d + i * h, h); };
    at::Tensor s =
        at::matmul(part(0), part(1).transpose(-2, -1)) / std::sqrt(static_cast<double>(h));
    heads.push_back(at::matmul(at::softmax(s, -1), part(2)));
  }
  expected = at::linear(at::cat(heads, -1), params["out.weight"], params["out.bias"]);
  EXPECT_TRUE(at::allclose(attention->forward(x), expected, 1e-5, 1e-6));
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

// forward_rows computes the last block for some rows only: the same values and parameter
// gradients as narrowing the full output, with a causal mask, F-RoPE with inactive tokens, on
// the fused (float32) and libtorch (float64) attention paths.
TEST_F(AttentionTest, TransformerOutputRowsMatchTheNarrowedFullOutput) {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    Transformer transformer(TransformerOptions(16, 2, 3));
    transformer->to(dtype);
    const int64_t B = 3, L = 9;
    at::Tensor x = at::randn({B, L, 16}, dtype);
    at::Tensor mask = at::ones({L, L}, at::kBool).tril().unsqueeze(0);
    mask.narrow(1, 0, 2).narrow(2, 0, 2).fill_(true);
    RotaryPositions rotary;
    rotary.seconds = (at::arange(L, dtype) / 30.0).unsqueeze(0).expand({B, L}).contiguous();
    rotary.active = at::arange(L).ge(2).unsqueeze(0);
    for (const auto& [start, count] : {std::pair<int64_t, int64_t>{0, 2}, {2, 7}, {4, 3}, {0, L}}) {
      transformer->zero_grad();
      at::Tensor full = transformer->forward(x, mask, rotary).narrow(1, start, count);
      full.pow(2).sum().backward();
      std::vector<at::Tensor> full_grads;
      for (const auto& p : transformer->parameters()) full_grads.push_back(p.grad().clone());
      transformer->zero_grad();
      at::Tensor rows = transformer->forward_rows(x, start, count, mask, rotary);
      ASSERT_EQ(rows.sizes(), full.sizes());
      EXPECT_LT((rows - full).abs().max().item<double>(), 1e-5) << start << " " << count;
      rows.pow(2).sum().backward();
      const auto params = transformer->parameters();
      for (size_t i = 0; i < params.size(); ++i) {
        EXPECT_LT((params[i].grad() - full_grads[i]).abs().max().item<double>(), 1e-4)
            << "parameter " << i << ", rows " << start << "+" << count;
      }
    }
    EXPECT_THROW(transformer->forward_rows(x, 5, 5, mask, rotary), Error);
    EXPECT_THROW(transformer->forward_rows(x, 0, 0, mask, rotary), Error);
  }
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
