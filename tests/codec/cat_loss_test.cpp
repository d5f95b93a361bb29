// The CAT objective: masked reconstruction and the dispersive regularizer, checked against the
// formula and against finite differences in double precision.
#include "trajcat/codec/cat_loss.h"

#include <gtest/gtest.h>

#include <cmath>

#include <ATen/ATen.h>
#include <torch/autograd.h>

#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

class CatLossTest : public ::testing::Test {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    torch::manual_seed(0);
  }
};

/// L_reg written out with loops over the pairs.
double reference_dispersive(const at::Tensor& latents, DispersiveDistance distance, double eta) {
  const int64_t B = latents.size(0);
  at::Tensor z = latents.reshape({B, -1});
  const double size = static_cast<double>(z.size(1));
  double total = 0;
  for (int64_t i = 0; i < B; ++i) {
    double sum = 0;
    for (int64_t j = 0; j < B; ++j) {
      if (j == i) continue;
      double d;
      if (distance == DispersiveDistance::kCosine) {
        d = 1 - (z[i] * z[j]).sum().item<double>() /
                    (z[i].norm().item<double>() * z[j].norm().item<double>());
      } else {
        d = (z[i] - z[j]).pow(2).sum().item<double>() / size;
      }
      sum += std::exp(-d / eta);
    }
    total += std::log(sum);
  }
  return total / static_cast<double>(B);
}

TEST_F(CatLossTest, DispersiveLossMatchesTheFormula) {
  at::Tensor z = at::randn({5, 4, 3}, at::kDouble);
  for (DispersiveDistance d : {DispersiveDistance::kCosine, DispersiveDistance::kL2}) {
    for (double eta : {1.0, 0.3}) {
      EXPECT_NEAR(dispersive_loss(z, d, eta).item<double>(), reference_dispersive(z, d, eta), 1e-10)
          << to_string(d) << " eta " << eta;
    }
  }
}

TEST_F(CatLossTest, DispersiveGradientMatchesFiniteDifferences) {
  for (DispersiveDistance d : {DispersiveDistance::kCosine, DispersiveDistance::kL2}) {
    at::Tensor z = at::randn({4, 2, 3}, at::kDouble).requires_grad_(true);
    const double eta = 0.7;
    at::Tensor analytic = torch::autograd::grad({dispersive_loss(z, d, eta)}, {z})[0];
    at::Tensor base = z.detach();
    const double h = 1e-6;
    at::Tensor flat = base.reshape({-1});
    for (int64_t i = 0; i < flat.numel(); ++i) {
      at::Tensor plus = flat.clone();
      plus[i] += h;
      at::Tensor minus = flat.clone();
      minus[i] -= h;
      const double numeric = (dispersive_loss(plus.view(base.sizes()), d, eta).item<double>() -
                              dispersive_loss(minus.view(base.sizes()), d, eta).item<double>()) /
                             (2 * h);
      EXPECT_NEAR(analytic.reshape({-1})[i].item<double>(), numeric, 1e-7)
          << to_string(d) << " element " << i;
    }
  }
}

TEST_F(CatLossTest, DispersiveLossRewardsSpreadAndNeedsTwoSamples) {
  at::Tensor same = at::ones({4, 2, 3}, at::kDouble);
  at::Tensor spread = at::randn({4, 2, 3}, at::kDouble);
  for (DispersiveDistance d : {DispersiveDistance::kCosine, DispersiveDistance::kL2}) {
    // Identical latents: every distance is 0, so L_reg = log(B − 1).
    EXPECT_NEAR(dispersive_loss(same, d, 1.0).item<double>(), std::log(3.0), 1e-12);
    EXPECT_LT(dispersive_loss(spread, d, 1.0).item<double>(), std::log(3.0));
    EXPECT_EQ(dispersive_loss(spread.narrow(0, 0, 1), d, 1.0).item<double>(), 0.0);
  }
  EXPECT_THROW(dispersive_loss(spread, DispersiveDistance::kCosine, 0.0), Error);
}

TEST_F(CatLossTest, ReconstructionIsMeanSquaredNormOverRealSteps) {
  at::Tensor a = at::zeros({2, 3, 2}, at::kDouble);
  at::Tensor r = at::zeros({2, 3, 2}, at::kDouble);
  r[0][0] = at::tensor({1.0, 1.0}, at::kDouble);  // ||.||² = 2
  r[1][2] = at::tensor({3.0, 0.0}, at::kDouble);  // ||.||² = 9, padded below
  EXPECT_NEAR(reconstruction_loss(r, a).item<double>(), 11.0 / 6.0, 1e-12);
  at::Tensor mask = at::ones({2, 3}, at::kBool);
  mask[1][2] = false;
  EXPECT_NEAR(reconstruction_loss(r, a, mask).item<double>(), 2.0 / 5.0, 1e-12);
  EXPECT_EQ(reconstruction_loss(r, a, at::zeros({2, 3}, at::kBool)).item<double>(), 0.0);
  EXPECT_THROW(reconstruction_loss(r, a.narrow(1, 0, 2)), Error);
  EXPECT_THROW(reconstruction_loss(r, a, at::ones({2, 2}, at::kBool)), Error);
}

TEST_F(CatLossTest, TotalIsReconstructionPlusLambdaTimesDispersive) {
  CatConfig c;
  c.action_dim = 2;
  c.lambda = 0.3;
  c.eta = 0.5;
  at::Tensor a = at::randn({4, 5, 2}, at::kDouble);
  at::Tensor r = at::randn({4, 5, 2}, at::kDouble);
  at::Tensor z = at::randn({4, 4, 2}, at::kDouble);
  CatLoss loss = cat_loss(c, r, z, a);
  EXPECT_NEAR(loss.reconstruction.item<double>(), reconstruction_loss(r, a).item<double>(), 1e-12);
  EXPECT_NEAR(loss.dispersive.item<double>(),
              dispersive_loss(z, DispersiveDistance::kCosine, 0.5).item<double>(), 1e-12);
  EXPECT_NEAR(loss.total.item<double>(),
              loss.reconstruction.item<double>() + 0.3 * loss.dispersive.item<double>(), 1e-12);
}

}  // namespace
}  // namespace trajcat::codec
