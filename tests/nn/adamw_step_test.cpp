// nn::clip_and_step against what it replaces, libtorch's clip_grad_norm_ followed by
// AdamW::step(): parameters, moments and step counts after several steps (clipping and not,
// weight decay, several parameter groups, a parameter without a gradient), the norm it
// returns, its independence of the thread count, and non-finite gradients.
#include "trajcat/nn/adamw_step.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/optim/adamw.h>

// clip_grad.h uses torch::Tensor without including its definition: types.h first.
#include <torch/types.h>
// (a block of its own, so that include sorting keeps the order)
#include <torch/nn/utils/clip_grad.h>

namespace trajcat::nn {
namespace {

using torch::optim::AdamW;
using torch::optim::AdamWOptions;
using torch::optim::AdamWParamState;

/// Parameters of several shapes (one larger than a block of the fused kernel), the same
/// values in every call.
std::vector<at::Tensor> make_params() {
  at::manual_seed(3);
  std::vector<at::Tensor> ps;
  for (auto shape : std::vector<std::vector<int64_t>>{{129, 70}, {7}, {3, 4, 5}, {1}, {20000}}) {
    ps.push_back(at::randn(shape).requires_grad_());
  }
  return ps;
}

/// Gradients for step `step`, scaled by `size` (large values are clipped).
void set_gradients(std::vector<at::Tensor>& ps, int step, double size, bool skip_last = false) {
  at::manual_seed(100 + step);
  for (size_t i = 0; i < ps.size(); ++i) {
    if (skip_last && i + 1 == ps.size()) {
      ps[i].mutable_grad().reset();
      continue;
    }
    ps[i].mutable_grad() = at::randn(ps[i].sizes()) * size;
  }
}

std::unique_ptr<AdamW> make_optimizer(std::vector<at::Tensor>& ps) {
  // Two groups with their own learning rate and weight decay.
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(std::vector<at::Tensor>(ps.begin(), ps.begin() + 2),
                      std::make_unique<AdamWOptions>(AdamWOptions(1e-2).weight_decay(0.01)));
  groups.emplace_back(std::vector<at::Tensor>(ps.begin() + 2, ps.end()),
                      std::make_unique<AdamWOptions>(AdamWOptions(3e-3).weight_decay(0.0)));
  return std::make_unique<AdamW>(std::move(groups));
}

double libtorch_step(AdamW& optimizer, std::vector<at::Tensor>& ps, double max_norm) {
  const double norm = torch::nn::utils::clip_grad_norm_(ps, max_norm);
  optimizer.step();
  return norm;
}

void expect_same_state(AdamW& a, AdamW& b, std::vector<at::Tensor>& pa,
                       std::vector<at::Tensor>& pb) {
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_TRUE(pa[i].allclose(pb[i], 1e-5, 1e-6))
        << "parameter " << i << ": max difference " << (pa[i] - pb[i]).abs().max().item<double>();
    auto key_a = c10::guts::to_string(pa[i].unsafeGetTensorImpl());
    auto key_b = c10::guts::to_string(pb[i].unsafeGetTensorImpl());
    ASSERT_EQ(a.state().count(key_a), b.state().count(key_b)) << "parameter " << i;
    if (!a.state().count(key_a)) continue;
    auto& sa = static_cast<AdamWParamState&>(*a.state()[key_a]);
    auto& sb = static_cast<AdamWParamState&>(*b.state()[key_b]);
    EXPECT_EQ(sa.step(), sb.step()) << "parameter " << i;
    EXPECT_TRUE(sa.exp_avg().allclose(sb.exp_avg(), 1e-5, 1e-7)) << "parameter " << i;
    EXPECT_TRUE(sa.exp_avg_sq().allclose(sb.exp_avg_sq(), 1e-5, 1e-9)) << "parameter " << i;
  }
}

TEST(AdamWStepTest, MatchesClipGradNormThenStep) {
  for (int threads : {1, 2}) {
    at::set_num_threads(threads);
    std::vector<at::Tensor> fused = make_params(), plain = make_params();
    auto fused_opt = make_optimizer(fused), plain_opt = make_optimizer(plain);
    for (int step = 0; step < 6; ++step) {
      // Steps 0–2 are clipped (norm ≈ 220 against 1), 3–5 are not (norm ≈ 0.2).
      const double size = step < 3 ? 1.0 : 1e-3;
      const bool skip_last = step == 4;  // a parameter without a gradient is left alone
      set_gradients(fused, step, size, skip_last);
      set_gradients(plain, step, size, skip_last);
      const double norm = clip_and_step(*fused_opt, 1.0);
      const double expected = libtorch_step(*plain_opt, plain, 1.0);
      EXPECT_NEAR(norm, expected, 1e-5 * expected) << "step " << step;
    }
    expect_same_state(*fused_opt, *plain_opt, fused, plain);
  }
}

TEST(AdamWStepTest, NormDoesNotDependOnTheThreadCount) {
  std::vector<double> norms;
  for (int threads : {1, 2, 3}) {
    at::set_num_threads(threads);
    std::vector<at::Tensor> ps = make_params();
    auto optimizer = make_optimizer(ps);
    set_gradients(ps, 0, 1.0);
    norms.push_back(clip_and_step(*optimizer, 1.0));
  }
  EXPECT_EQ(norms[0], norms[1]);
  EXPECT_EQ(norms[0], norms[2]);
}

TEST(AdamWStepTest, NonFiniteGradientsGiveANonFiniteNormAndParameters) {
  std::vector<at::Tensor> ps = make_params();
  auto optimizer = make_optimizer(ps);
  set_gradients(ps, 0, 1.0);
  ps[2].mutable_grad()[0][0][0] = std::nan("");
  EXPECT_FALSE(std::isfinite(clip_and_step(*optimizer, 1.0)));
  EXPECT_TRUE(ps[0].isnan().any().item<bool>());  // as libtorch: every parameter is scaled by NaN
}

TEST(AdamWStepTest, NoGradientsIsNoStep) {
  std::vector<at::Tensor> ps = make_params();
  auto optimizer = make_optimizer(ps);
  const at::Tensor before = ps[0].clone();
  EXPECT_EQ(clip_and_step(*optimizer, 1.0), 0.0);
  EXPECT_TRUE(ps[0].equal(before));
  EXPECT_TRUE(optimizer->state().empty());
}

}  // namespace
}  // namespace trajcat::nn
