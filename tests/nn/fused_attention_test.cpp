// The fused CPU attention kernel against libtorch's bmm–softmax–bmm: values and gradients.
#include "nn/fused_attention.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <tuple>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/autograd.h>

#include "trajcat/core/error.h"

namespace trajcat::nn {
namespace {

at::Tensor reference(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                     const at::Tensor& bias, double scale) {
  at::Tensor s = at::bmm(q, k.transpose(1, 2)) * scale;
  if (bias.defined()) s = s + bias;
  return at::bmm(at::softmax(s, -1), v);
}

/// Additive causal bias [1, L, L]: key j visible to query i when j ≤ i or j < 2.
at::Tensor causal_bias(int64_t L) {
  at::Tensor i = at::arange(L).unsqueeze(1), j = at::arange(L).unsqueeze(0);
  at::Tensor visible = (j <= i).logical_or(j < 2);
  return at::zeros({1, L, L}).masked_fill_(visible.logical_not(),
                                           -std::numeric_limits<double>::infinity());
}

enum class Bias { kNone, kShared, kPerMatrix };

/// (key length Lk, query rows Lq ≤ Lk: the last Lq rows of the self-attention, head dim, bias)
class FusedAttentionTest
    : public ::testing::TestWithParam<std::tuple<int64_t, int64_t, int64_t, Bias>> {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    at::manual_seed(3);
  }
};

TEST_P(FusedAttentionTest, MatchesBatchedProductsInValueAndGradient) {
  const auto [L, Lq, h, bias_kind] = GetParam();
  const int64_t M = 12;
  at::Tensor q = at::randn({M, Lq, h}).requires_grad_();
  at::Tensor k = at::randn({M, L, h}).requires_grad_();
  at::Tensor v = at::randn({M, L, h}).requires_grad_();
  at::Tensor bias;
  if (bias_kind == Bias::kShared) bias = causal_bias(L).narrow(1, L - Lq, Lq);
  if (bias_kind == Bias::kPerMatrix) bias = at::randn({M, Lq, L}).clamp_(-2, 2);
  const double scale = 1.0 / std::sqrt(static_cast<double>(h));
  ASSERT_TRUE(fused_attention_applies(q, k));

  at::Tensor y = fused_attention(q, k, v, bias, scale);
  at::Tensor y_ref = reference(q, k, v, bias, scale);
  ASSERT_EQ(y.sizes(), y_ref.sizes());
  EXPECT_LT((y - y_ref).abs().max().item<double>(), 1e-5);

  at::Tensor dy = at::randn({M, Lq, h});
  auto g = torch::autograd::grad({y}, {q, k, v}, {dy});
  auto g_ref = torch::autograd::grad({y_ref}, {q, k, v}, {dy});
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_LT((g[i] - g_ref[i]).abs().max().item<double>(), 1e-4) << "gradient " << i;
  }

  at::NoGradGuard no_grad;  // the inference path, without the autograd function
  EXPECT_LT((fused_attention(q, k, v, bias, scale) - y_ref).abs().max().item<double>(), 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Shapes, FusedAttentionTest,
                         ::testing::Values(std::make_tuple(1, 1, 8, Bias::kNone),
                                           std::make_tuple(5, 5, 8, Bias::kShared),
                                           std::make_tuple(20, 20, 32, Bias::kNone),
                                           std::make_tuple(20, 20, 32, Bias::kShared),
                                           std::make_tuple(21, 21, 64, Bias::kPerMatrix),
                                           std::make_tuple(54, 54, 32, Bias::kShared),
                                           std::make_tuple(70, 70, 7, Bias::kPerMatrix),
                                           // fewer query rows than keys (a last layer)
                                           std::make_tuple(20, 16, 32, Bias::kShared),
                                           std::make_tuple(54, 4, 32, Bias::kNone),
                                           std::make_tuple(13, 1, 8, Bias::kPerMatrix),
                                           std::make_tuple(70, 9, 7, Bias::kShared)));

TEST(FusedAttention, TakesNonContiguousInputsAndOneThread) {
  at::set_num_threads(1);
  at::Tensor base = at::randn({3, 6, 4, 16});  // [L?] permuted views, as attention makes them
  at::Tensor q = base.permute({0, 2, 1, 3}).reshape({12, 6, 16});
  at::Tensor k = at::randn({12, 16, 6}).transpose(1, 2);
  at::Tensor v = at::randn({12, 6, 16});
  EXPECT_LT((fused_attention(q, k, v, at::Tensor(), 0.25) - reference(q, k, v, at::Tensor(), 0.25))
                .abs()
                .max()
                .item<double>(),
            1e-5);
  at::set_num_threads(2);
}

TEST(FusedAttention, LeavesWhatItDoesNotTakeToLibtorch) {
  const at::Tensor k = at::randn({2, 4, 8});
  EXPECT_FALSE(fused_attention_applies(at::randn({2, 4, 8}, at::kDouble), k));
  EXPECT_FALSE(fused_attention_applies(at::randn({2, kMaxFusedAttentionLength + 1, 8}), k));
  EXPECT_FALSE(fused_attention_applies(k, at::randn({2, kMaxFusedAttentionLength + 1, 8})));
  EXPECT_FALSE(fused_attention_applies(at::randn({4, 8}), k));
  // k and v must agree; so must the head dims and the bias's rows and columns.
  EXPECT_THROW(fused_attention(at::randn({2, 4, 8}), at::randn({2, 5, 8}), at::randn({2, 4, 8}),
                               at::Tensor(), 1.0),
               Error);
  EXPECT_THROW(fused_attention(at::randn({2, 4, 8}), at::randn({2, 5, 4}), at::randn({2, 5, 4}),
                               at::Tensor(), 1.0),
               Error);
  EXPECT_THROW(fused_attention(at::randn({2, 3, 8}), at::randn({2, 4, 8}), at::randn({2, 4, 8}),
                               at::zeros({1, 4, 4}), 1.0),
               Error);
  EXPECT_THROW(fused_attention(at::randn({2, 4, 8}), at::randn({2, 4, 8}), at::randn({2, 4, 8}),
                               at::zeros({3, 4, 4}), 1.0),
               Error);
}

}  // namespace
}  // namespace trajcat::nn
