// The few-row inference product (src/nn/small_gemm.cpp) and nn::linear's use of it, against
// libtorch's at::linear.
#include "nn/small_gemm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/autograd.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/linear.h"

namespace trajcat::nn {
namespace {

double max_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

/// (rows, in, out, threads, bias): tails in every dimension (rows and out not multiples of 3,
/// in not a multiple of 8), one to many threads.
class SmallGemmTest
    : public ::testing::TestWithParam<std::tuple<int64_t, int64_t, int64_t, int, bool>> {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    at::manual_seed(5);
  }
};

TEST_P(SmallGemmTest, MatchesAtLinear) {
  const auto [rows, in, out, threads, with_bias] = GetParam();
  at::Tensor x = at::randn({1, rows, in});
  at::Tensor w = at::randn({out, in}) / 8.0;
  at::Tensor b = with_bias ? at::randn({out}) : at::Tensor();
  ASSERT_TRUE(small_linear_applies(x, w, b));
  at::Tensor y = small_linear(x, w, b, threads);
  at::Tensor ref = at::linear(x, w, b);
  ASSERT_EQ(y.sizes(), ref.sizes());
  EXPECT_LT(max_diff(y, ref), 1e-4 * std::max<double>(1.0, std::sqrt(in / 16.0)));
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, SmallGemmTest,
    ::testing::Values(std::make_tuple(1, 1, 1, 1, true), std::make_tuple(1, 8, 3, 2, false),
                      std::make_tuple(2, 13, 7, 2, true), std::make_tuple(20, 512, 2048, 2, true),
                      std::make_tuple(20, 2048, 512, 2, true),
                      std::make_tuple(54, 128, 512, 1, true),
                      std::make_tuple(64, 130, 100, 3, false), std::make_tuple(5, 64, 2, 4, true)));

TEST(SmallGemm, RefusesWhatItDoesNotTake) {
  const at::Tensor w = at::randn({16, 8}), b = at::randn({16});
  EXPECT_FALSE(small_linear_applies(at::randn({kSmallGemmMaxRows + 1, 8}), w, b));
  EXPECT_FALSE(small_linear_applies(at::randn({4, 8}, at::kDouble), w, b));
  EXPECT_FALSE(small_linear_applies(at::randn({4, 8}), at::randn({8, 16}).t(), b));  // strided
  EXPECT_FALSE(small_linear_applies(at::randn({4, 7}), w, b));
  EXPECT_FALSE(small_linear_applies(at::randn({4, 8}), w, at::randn({15})));
  EXPECT_THROW(small_linear(at::randn({4, 7}), w, b, 2), Error);
}

// nn::linear takes the kernel for inference products large enough to split and stays
// differentiable (libtorch's path) whenever an input requires grad.
TEST(SmallGemm, LinearDispatchKeepsValuesAndGradients) {
  at::set_num_threads(2);
  at::manual_seed(6);
  at::Tensor x = at::randn({1, 20, 512});
  at::Tensor w = (at::randn({2048, 512}) / 16.0).requires_grad_();
  at::Tensor b = at::randn({2048}).requires_grad_();
  at::Tensor ref;
  {
    at::NoGradGuard no_grad;
    ref = at::linear(x, w, b);
  }
  {
    at::InferenceMode inference;
    EXPECT_LT(max_diff(linear(x, w, b), ref), 1e-4);
    EXPECT_LT(max_diff(linear(x.narrow(1, 2, 9), w, b), ref.narrow(1, 2, 9)), 1e-4);
  }
  at::Tensor y = linear(x, w, b);
  ASSERT_TRUE(y.requires_grad());
  auto g = torch::autograd::grad({y.sum()}, {b});
  EXPECT_LT(max_diff(g[0], at::full({2048}, 20.0)), 1e-4);
}

}  // namespace
}  // namespace trajcat::nn
