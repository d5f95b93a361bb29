// The fused F-RoPE rotation against apply_rotation's formula: values and gradients, for the
// stacked, permuted query–key view attention passes and for plain [B, H, L, h] tensors, with
// a table per batch row and a shared one.
#include "nn/fused_rotary.h"

#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/autograd.h>

namespace trajcat::nn {
namespace {

at::Tensor formula(const at::Tensor& x, const RotaryTable& t) {
  const int64_t half = t.cos.size(3);
  at::Tensor x1 = x.narrow(-1, 0, half), x2 = x.narrow(-1, half, half);
  return at::cat({x1 * t.cos - x2 * t.sin, x1 * t.sin + x2 * t.cos}, -1);
}

RotaryTable table_for(int64_t table_batch, int64_t L, int64_t h) {
  at::Tensor seconds = at::rand({table_batch, L}) * 2.0;
  RotaryPositions positions;
  positions.seconds = seconds;
  return rotary_table(positions, h, at::kFloat);
}

void expect_matches(const at::Tensor& x, const RotaryTable& table) {
  ASSERT_TRUE(fused_rotation_applies(x, table));
  at::Tensor dy = at::randn(x.sizes());
  at::Tensor y = fused_rotation(x, table);
  at::Tensor y_ref = formula(x, table);
  EXPECT_TRUE(y.is_contiguous());
  EXPECT_TRUE(y.allclose(y_ref, 1e-5, 1e-6)) << (y - y_ref).abs().max();
  at::Tensor g = torch::autograd::grad({y}, {x}, {dy})[0];
  at::Tensor g_ref = torch::autograd::grad({y_ref}, {x}, {dy})[0];
  EXPECT_TRUE(g.allclose(g_ref, 1e-5, 1e-6)) << (g - g_ref).abs().max();
}

TEST(FusedRotaryTest, StackedQueriesAndKeysFromAPermutedView) {
  for (int threads : {1, 2}) {
    at::set_num_threads(threads);
    at::manual_seed(9);
    const int64_t B = 3, L = 7, H = 2, h = 8;
    // As attention makes it: [B, L, 3, H, h] → [3, B, H, L, h], the first two stacked.
    at::Tensor qkv = at::randn({B, L, 3 * H * h}).requires_grad_();
    at::Tensor qk = qkv.view({B, L, 3, H, h}).permute({2, 0, 3, 1, 4}).narrow(0, 0, 2);
    expect_matches(qk, table_for(B, L, h));
    expect_matches(qk, table_for(1, L, h));
  }
}

TEST(FusedRotaryTest, PlainTensorsAndWhatItLeavesToTheFormula) {
  at::set_num_threads(2);
  at::manual_seed(10);
  at::Tensor x = at::randn({2, 4, 5, 16}).requires_grad_();
  expect_matches(x, table_for(2, 5, 16));
  // Without grad mode: the same values, no graph.
  const RotaryTable table = table_for(1, 5, 16);
  at::NoGradGuard no_grad;
  at::Tensor y = fused_rotation(x, table);
  EXPECT_FALSE(y.requires_grad());
  EXPECT_TRUE(y.allclose(formula(x, table), 1e-5, 1e-6));
  EXPECT_FALSE(fused_rotation_applies(x.to(at::kDouble), table));
  EXPECT_FALSE(fused_rotation_applies(x.transpose(2, 3), table));  // last dim not contiguous
}

}  // namespace
}  // namespace trajcat::nn
