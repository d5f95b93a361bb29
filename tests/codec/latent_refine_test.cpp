// Latent refinement (codec/latent_refine.h): never worse per window, lower overall, the model
// untouched, the encoder's unit-RMS constraint kept, explicit times honoured, bad options refused.
#include "trajcat/codec/latent_refine.h"

#include <gtest/gtest.h>

#include <ATen/ATen.h>
#include <c10/core/InferenceMode.h>
#include <torch/autograd.h>

#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

constexpr int64_t kD = 3;

CatModel tiny_model(LatentNorm norm) {
  torch::manual_seed(0);
  CatConfig c = CatConfig::preset("tiny");
  c.action_dim = kD;
  c.latent_norm = norm;
  CatModel model(c);
  model->eval();
  return model;
}

/// Squared error per window [B] of decoding z against x over the real steps.
at::Tensor errors(CatModel& model, const at::Tensor& z, const at::Tensor& x, const at::Tensor& fs,
                  const at::Tensor& mask) {
  torch::NoGradGuard no_grad;
  return ((model->decode(z, fs, x.size(1)) - x).pow(2) * mask.unsqueeze(-1)).sum({1, 2});
}

class LatentRefineTest : public ::testing::Test {
 protected:
  void SetUp() override { at::set_num_threads(1); }
};

TEST_F(LatentRefineTest, NeverWorsePerWindowAndBetterOverall) {
  for (LatentNorm norm : {LatentNorm::kNone, LatentNorm::kRms}) {
    CatModel model = tiny_model(norm);
    torch::manual_seed(1);
    const at::Tensor x = at::randn({6, 12, kD}) * 0.5;
    const at::Tensor fs = at::full({6}, 12.0);
    at::Tensor mask = at::ones({6, 12}, at::kBool);
    mask[5].narrow(0, 8, 4).fill_(false);  // a padded window
    at::Tensor z0;
    {
      torch::NoGradGuard no_grad;  // as a caller in inference mode
      z0 = model->encode(x, fs, mask);
    }
    const auto before_weights = model->parameters()[0].clone();
    LatentRefineOptions o;
    o.steps = 25;
    at::Tensor z;
    {
      torch::NoGradGuard no_grad;
      z = refine_latents(model, z0, x, fs, mask, {}, o);
    }
    {
      c10::InferenceMode inference;  // as policy and tokenizer decode paths run
      // Inputs made in inference mode too (they cannot be saved for backward).
      const at::Tensor xi = x.clone(), zi0 = model->encode(xi, fs, mask);
      const at::Tensor zi = refine_latents(model, zi0, xi, fs, mask, {}, o);
      EXPECT_TRUE(at::allclose(zi, z, 1e-5, 1e-6));
    }
    EXPECT_FALSE(z.requires_grad());
    EXPECT_EQ(z.sizes(), z0.sizes());
    const at::Tensor e0 = errors(model, z0, x, fs, mask), e1 = errors(model, z, x, fs, mask);
    EXPECT_TRUE((e1 <= e0 + 1e-6).all().item<bool>()) << e0 << e1;
    EXPECT_LT(e1.sum().item<double>(), 0.9 * e0.sum().item<double>());
    if (norm == LatentNorm::kRms) {
      EXPECT_TRUE(at::allclose(z.pow(2).mean(-1), at::ones({6, 4}), 1e-4, 1e-4));
    }
    // The model's weights and gradients are left as they were.
    EXPECT_TRUE(at::equal(model->parameters()[0], before_weights));
    for (const auto& p : model->parameters()) EXPECT_FALSE(p.grad().defined());
    // Zero steps: the encoder's latents.
    o.steps = 0;
    EXPECT_TRUE(at::equal(refine_latents(model, z0, x, fs, mask, {}, o), z0));
  }
}

TEST_F(LatentRefineTest, ExplicitTimesAreTheDecoderTimes) {
  CatModel model = tiny_model(LatentNorm::kNone);
  torch::manual_seed(2);
  const at::Tensor x = at::randn({2, 10, kD});
  const at::Tensor fs = at::full({2}, 10.0);
  // Jittered times from each chunk's start.
  const at::Tensor times =
      at::arange(10, at::kFloat).unsqueeze(0).repeat({2, 1}) / 10.0 + at::rand({2, 10}) * 0.02;
  const at::Tensor mask = at::ones({2, 10}, at::kBool);
  at::Tensor z0 = model->encode_at(x, times, fs).detach();
  LatentRefineOptions o;
  o.steps = 20;
  const at::Tensor z = refine_latents(model, z0, x, fs, mask, times, o);
  torch::NoGradGuard no_grad;
  const double before = (model->decode_at(z0, times, fs) - x).pow(2).sum().item<double>();
  const double after = (model->decode_at(z, times, fs) - x).pow(2).sum().item<double>();
  EXPECT_LT(after, 0.9 * before);
}

TEST_F(LatentRefineTest, BadArgumentsAreRefused) {
  CatModel model = tiny_model(LatentNorm::kNone);
  const at::Tensor x = at::randn({2, 10, kD}), fs = at::full({2}, 10.0);
  const at::Tensor z = model->encode(x, fs).detach();
  LatentRefineOptions o;
  o.steps = -1;
  EXPECT_THROW(refine_latents(model, z, x, fs, {}, {}, o), Error);
  o.steps = 3;
  o.lr = 0.0;
  EXPECT_THROW(refine_latents(model, z, x, fs, {}, {}, o), Error);
  o.lr = 0.05;
  EXPECT_THROW(refine_latents(model, z, x.narrow(0, 0, 1), fs, {}, {}, o), Error);
  EXPECT_THROW(refine_latents(model, z, x, fs, at::ones({2, 7}, at::kBool), {}, o), Error);
}

}  // namespace
}  // namespace trajcat::codec
