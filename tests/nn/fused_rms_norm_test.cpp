// The fused CPU RMSNorm against the tensor expression it replaces: values and gradients, on
// one and two threads, for row counts that do and do not divide among the threads, and the
// module taking the fused path only where it applies.
#include "nn/fused_rms_norm.h"

#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/autograd.h>

#include "trajcat/nn/rms_norm.h"

namespace trajcat::nn {
namespace {

at::Tensor reference(const at::Tensor& x, const at::Tensor& w, double eps) {
  return x * x.pow(2).mean(-1, true).add(eps).rsqrt() * w;
}

class FusedRmsNormTest : public ::testing::TestWithParam<std::tuple<int, int64_t, int64_t>> {};

TEST_P(FusedRmsNormTest, MatchesTheExpressionInValuesAndGradients) {
  const auto [threads, rows, D] = GetParam();
  at::set_num_threads(threads);
  at::manual_seed(5);
  at::Tensor x = (at::randn({rows, 3, D}) * 2.0 + 0.5).requires_grad_();
  at::Tensor w = (at::rand({D}) + 0.5).requires_grad_();
  at::Tensor dy = at::randn({rows, 3, D});
  ASSERT_TRUE(fused_rms_norm_applies(x, w));

  at::Tensor y = fused_rms_norm(x, w, 1e-6);
  auto g = torch::autograd::grad({y}, {x, w}, {dy});
  at::Tensor y_ref = reference(x, w, 1e-6);
  auto g_ref = torch::autograd::grad({y_ref}, {x, w}, {dy});
  EXPECT_TRUE(y.allclose(y_ref, 1e-5, 1e-6));
  EXPECT_TRUE(g[0].allclose(g_ref[0], 1e-4, 1e-5)) << (g[0] - g_ref[0]).abs().max();
  EXPECT_TRUE(g[1].allclose(g_ref[1], 1e-4, 1e-4)) << (g[1] - g_ref[1]).abs().max();
  // Without grad mode it is the same forward, with no graph.
  at::NoGradGuard no_grad;
  at::Tensor y_plain = fused_rms_norm(x, w, 1e-6);
  EXPECT_FALSE(y_plain.requires_grad());
  EXPECT_TRUE(y_plain.equal(y.detach()));
}

INSTANTIATE_TEST_SUITE_P(Shapes, FusedRmsNormTest,
                         ::testing::Values(std::make_tuple(1, 7, 16), std::make_tuple(2, 7, 16),
                                           std::make_tuple(2, 300, 128), std::make_tuple(2, 1, 1)));

TEST(FusedRmsNormTest, NonContiguousInputAndTheModuleAgree) {
  at::set_num_threads(2);
  at::manual_seed(6);
  RMSNorm norm(8);
  {
    at::NoGradGuard no_grad;
    norm->weight().uniform_(0.5, 1.5);
  }
  at::Tensor x = at::randn({8, 5}).t();  // [5, 8], not contiguous
  EXPECT_TRUE(norm->forward(x).allclose(reference(x, norm->weight(), 1e-6), 1e-5, 1e-6));
  // A double input is not fused and still goes through the expression.
  at::Tensor xd = x.to(at::kDouble);
  EXPECT_FALSE(fused_rms_norm_applies(xd, norm->weight()));
}

}  // namespace
}  // namespace trajcat::nn
