// nn::linear through oneDNN's GEMM (src/nn/onednn_gemm.cpp) against libtorch's at::linear:
// values and the gradients of x, weight and bias, for one and many rows, 3-D and strided
// inputs, with and without bias; the operands are never written.
#include "nn/onednn_gemm.h"

#include <gtest/gtest.h>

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

/// (rows, in, out, bias): one row (where a broadcast bias is its own storage), tails, the
/// training shapes' orders of magnitude.
class OneDnnLinearTest
    : public ::testing::TestWithParam<std::tuple<int64_t, int64_t, int64_t, bool>> {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    at::manual_seed(11);
    if (!onednn_gemm_applies(at::zeros({1, 4}), at::zeros({3, 4}), at::Tensor())) {
      GTEST_SKIP() << "built without oneDNN (libdnnl-dev) or TRAJCAT_BLAS_LINEAR=1";
    }
  }
};

TEST_P(OneDnnLinearTest, ValuesAndGradientsMatchAtLinear) {
  const auto [rows, in, out, with_bias] = GetParam();
  at::Tensor x = at::randn({2, rows, in}).requires_grad_();
  at::Tensor w = (at::randn({out, in}) / 8.0).requires_grad_();
  at::Tensor b = with_bias ? at::randn({out}).requires_grad_() : at::Tensor();
  const at::Tensor w_before = w.detach().clone();
  const at::Tensor b_before = with_bias ? b.detach().clone() : at::Tensor();
  at::Tensor y = onednn_linear(x, w, b);
  at::Tensor expected = at::linear(x, w, b);
  ASSERT_EQ(y.sizes(), expected.sizes());
  EXPECT_LT(max_diff(y, expected), 1e-4);
  at::Tensor grad = at::randn_like(y);
  std::vector<at::Tensor> inputs = {x, w};
  if (with_bias) inputs.push_back(b);
  auto got = torch::autograd::grad({y}, inputs, {grad});
  auto want = torch::autograd::grad({expected}, inputs, {grad});
  for (size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_LT(max_diff(got[i], want[i]), 1e-3 * (1 + want[i].abs().max().item<double>())) << i;
  }
  EXPECT_TRUE(at::equal(w.detach(), w_before));
  if (with_bias) {
    EXPECT_TRUE(at::equal(b.detach(), b_before));
  }
}

TEST_P(OneDnnLinearTest, InferenceMatchesAndLeavesTheBiasAlone) {
  const auto [rows, in, out, with_bias] = GetParam();
  at::NoGradGuard no_grad;
  at::Tensor x = at::randn({rows, in});
  at::Tensor w = at::randn({out, in}) / 8.0;
  at::Tensor b = with_bias ? at::randn({out}) : at::Tensor();
  const at::Tensor b_before = with_bias ? b.clone() : at::Tensor();
  for (int repeat = 0; repeat < 2; ++repeat) {
    EXPECT_LT(max_diff(onednn_linear(x, w, b), at::linear(x, w, b)), 1e-4) << repeat;
    EXPECT_LT(max_diff(linear(x, w, b), at::linear(x, w, b)), 1e-4) << repeat;
  }
  if (with_bias) {
    EXPECT_TRUE(at::equal(b, b_before));
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, OneDnnLinearTest,
                         ::testing::Values(std::make_tuple(1, 7, 5, true),
                                           std::make_tuple(1, 128, 384, true),
                                           std::make_tuple(3, 9, 1, false),
                                           std::make_tuple(37, 129, 70, true),
                                           std::make_tuple(640, 128, 512, true),
                                           std::make_tuple(200, 512, 2048, false)));

TEST(OneDnnLinear, StridedInputsAndSecondDerivatives) {
  at::manual_seed(3);
  if (!onednn_gemm_applies(at::zeros({1, 4}), at::zeros({3, 4}), at::Tensor())) GTEST_SKIP();
  // A transposed (non-contiguous) input and weight.
  at::Tensor x = at::randn({6, 10}).t().requires_grad_();  // [10, 6], strided
  at::Tensor w = at::randn({6, 4}).t().requires_grad_();   // [4, 6], strided
  at::Tensor b = at::randn({4}).requires_grad_();
  EXPECT_LT(max_diff(onednn_linear(x, w, b), at::linear(x, w, b)), 1e-5);
  // A gradient of a gradient: the backward builds a graph with libtorch's ops.
  at::Tensor y = onednn_linear(x, w, b).pow(2).sum();
  at::Tensor y_ref = at::linear(x, w, b).pow(2).sum();
  auto gx = torch::autograd::grad({y}, {x}, {}, true, true)[0];
  auto gx_ref = torch::autograd::grad({y_ref}, {x}, {}, true, true)[0];
  auto gw = torch::autograd::grad({gx.sum()}, {w})[0];
  auto gw_ref = torch::autograd::grad({gx_ref.sum()}, {w})[0];
  EXPECT_LT(max_diff(gx, gx_ref), 1e-4);
  EXPECT_LT(max_diff(gw, gw_ref), 1e-4);
}

TEST(OneDnnLinear, RejectsOperandsItDoesNotTake) {
  EXPECT_FALSE(onednn_gemm_applies(at::zeros({2, 4}, at::kDouble), at::zeros({3, 4}, at::kDouble),
                                   at::Tensor()));
  EXPECT_FALSE(onednn_gemm_applies(at::zeros({2, 5}), at::zeros({3, 4}), at::Tensor()));
  EXPECT_FALSE(onednn_gemm_applies(at::zeros({2, 4}), at::zeros({3, 4}), at::zeros({2})));
  EXPECT_FALSE(onednn_gemm_applies(at::zeros({0, 4}), at::zeros({3, 4}), at::Tensor()));
  EXPECT_THROW(onednn_linear(at::zeros({2, 5}), at::zeros({3, 4}), at::Tensor()), Error);
}

}  // namespace
}  // namespace trajcat::nn
