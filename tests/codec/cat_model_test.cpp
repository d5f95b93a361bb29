// CatModel: shapes, the decoder's causal mask, padding, ablation switches and argument errors.
#include "trajcat/codec/cat_model.h"

#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include <ATen/ATen.h>
#include <torch/autograd.h>

#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_masks.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

constexpr int64_t kD = 3;

CatConfig tiny_config() {
  CatConfig c = CatConfig::preset("tiny");
  c.action_dim = kD;
  return c;
}

class CatModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    torch::manual_seed(0);
  }
};

TEST_F(CatModelTest, ShapesOfEncodeDecodeAndForward) {
  CatConfig c = tiny_config();
  c.latent_dim = 5;
  CatModel model(c);
  at::Tensor actions = at::randn({2, 20, kD});
  at::Tensor fs = at::tensor({20.0, 10.0});
  at::Tensor z = model->encode(actions, fs);
  ASSERT_EQ(z.sizes(), (at::IntArrayRef{2, 4, 5}));
  // latent_norm = rms: unit RMS per latent token.
  EXPECT_TRUE(at::allclose(z.pow(2).mean(-1), at::ones({2, 4}), 1e-4, 1e-4));
  EXPECT_EQ(model->decode(z, fs, 7).sizes(), (at::IntArrayRef{2, 7, kD}));
  at::Tensor ts = std::get<0>(at::rand({2, 11}).sort(1)) * 1.3 - 0.1;
  EXPECT_EQ(model->decode_at(z, ts, fs).sizes(), (at::IntArrayRef{2, 11, kD}));
  CatOutput out = model->forward(actions, fs);
  EXPECT_EQ(out.reconstruction.sizes(), actions.sizes());
  EXPECT_TRUE(at::equal(out.latents, z));
  // decode(n) is decode_at at t / fs.
  at::Tensor steps = at::arange(7, at::kFloat).unsqueeze(0) / fs.unsqueeze(1);
  EXPECT_TRUE(at::allclose(model->decode(z, fs, 7), model->decode_at(z, steps, fs)));
}

TEST_F(CatModelTest, DecoderMasksHaveTheDocumentedPattern) {
  at::Tensor ts = at::arange(3, at::kFloat).unsqueeze(0);
  at::Tensor causal = decoder_attention_mask(2, ts, DecoderMask::kCausal)[0].to(at::kInt);
  at::Tensor expected = at::tensor({1, 1, 0, 0, 0,  //
                                    1, 1, 0, 0, 0,  //
                                    1, 1, 1, 0, 0,  //
                                    1, 1, 1, 1, 0,  //
                                    1, 1, 1, 1, 1})
                            .view({5, 5})
                            .to(at::kInt);
  EXPECT_TRUE(at::equal(causal, expected)) << causal;
  EXPECT_TRUE(decoder_attention_mask(2, ts, DecoderMask::kFull).all().item<bool>());
  at::Tensor valid = at::tensor({1, 0}).to(at::kBool).unsqueeze(0);
  at::Tensor enc = encoder_attention_mask(1, valid)[0].to(at::kInt);
  EXPECT_TRUE(at::equal(enc, at::tensor({1, 1, 0, 1, 1, 0, 1, 1, 0}).view({3, 3}).to(at::kInt)));
}

TEST_F(CatModelTest, StepMaskIsTheTimestampMaskOfStepTimes) {
  at::Tensor ts = (at::arange(6, at::kFloat) / 20.0).unsqueeze(0);
  for (DecoderMask mode : {DecoderMask::kCausal, DecoderMask::kFull}) {
    EXPECT_TRUE(at::equal(decoder_step_mask(3, 6, mode, at::TensorOptions()),
                          decoder_attention_mask(3, ts, mode)));
  }
}

TEST_F(CatModelTest, DecodeAtStepTimesEqualsDecode) {
  CatModel model(tiny_config());
  at::Tensor z = at::randn({2, 4, kD});
  at::Tensor fs = at::tensor({10.0f, 25.0f});
  at::Tensor ts = at::arange(7, at::kFloat).unsqueeze(0) / fs.unsqueeze(1);
  EXPECT_TRUE(at::allclose(model->decode(z, fs, 7), model->decode_at(z, ts, fs), 1e-6, 1e-7));
  // All-true padding mask: the encoder skips the mask, with the same result as without one.
  at::Tensor a = at::randn({2, 7, kD});
  EXPECT_TRUE(at::equal(model->encode(a, fs, at::ones({2, 7}, at::kBool)), model->encode(a, fs)));
}

/// Gradient of decoded output step t w.r.t. every query timestamp (the query inputs: the time
/// embedding and the rotary position of each query come from its timestamp).
at::Tensor timestamp_gradient(CatModel& model, int64_t t) {
  at::Tensor z = at::randn({1, 4, kD});
  at::Tensor ts = (at::arange(8, at::kFloat) / 8.0).unsqueeze(0).requires_grad_(true);
  at::Tensor out = model->decode_at(z, ts, at::tensor({8.0}));
  return torch::autograd::grad({out.select(1, t).sum()}, {ts})[0][0];
}

TEST_F(CatModelTest, CausalDecoderOutputIgnoresLaterQueries) {
  CatModel model(tiny_config());
  const int64_t t = 3;
  at::Tensor g = timestamp_gradient(model, t);
  EXPECT_TRUE(at::equal(g.narrow(0, t + 1, 8 - t - 1), at::zeros({8 - t - 1}))) << g;
  EXPECT_GT(g.narrow(0, 0, t + 1).abs().sum().item<double>(), 0.0) << g;
}

TEST_F(CatModelTest, FullDecoderOutputSeesLaterQueries) {
  CatConfig c = tiny_config();
  c.decoder_mask = DecoderMask::kFull;
  CatModel model(c);
  const int64_t t = 3;
  at::Tensor g = timestamp_gradient(model, t);
  for (int64_t j = t + 1; j < 8; ++j) EXPECT_NE(g[j].item<float>(), 0.0f) << "query " << j;
}

TEST_F(CatModelTest, PaddedStepsAreIgnoredByTheEncoder) {
  CatModel model(tiny_config());
  at::Tensor actions = at::randn({2, 10, kD});
  at::Tensor mask = at::ones({2, 10}, at::kBool);
  mask.narrow(1, 6, 4).fill_(false);
  at::Tensor fs = at::tensor({10.0, 10.0});
  at::Tensor z = model->encode(actions, fs, mask);
  at::Tensor changed = actions.clone();
  changed.narrow(1, 6, 4).normal_();
  EXPECT_TRUE(at::allclose(model->encode(changed, fs, mask), z, 1e-5, 1e-5));
  EXPECT_FALSE(at::allclose(model->encode(changed, fs), model->encode(actions, fs)));
  // A float 0/1 mask is accepted too.
  EXPECT_TRUE(at::allclose(model->encode(actions, fs, mask.to(at::kFloat)), z));
}

TEST_F(CatModelTest, EveryAblationSwitchTrains) {
  std::vector<std::function<void(CatConfig&)>> switches = {
      [](CatConfig& c) { c.pos_encoding = PosEncoding::kLearned; },
      [](CatConfig& c) { c.decoder_mask = DecoderMask::kFull; },
      [](CatConfig& c) { c.freq_conditioning = false; },
      [](CatConfig& c) { c.query_time_embedding = false; },
      [](CatConfig& c) { c.latent_norm = LatentNorm::kNone; },
      [](CatConfig& c) { c.dispersive_distance = DispersiveDistance::kL2; },
      [](CatConfig& c) { c.num_latents = 1; },
      [](CatConfig& c) { c.lambda = 0; },
      [](CatConfig& c) { c.latent_span_s = 1.0; },
  };
  for (size_t i = 0; i < switches.size(); ++i) {
    CatConfig c = tiny_config();
    switches[i](c);
    CatModel model(c);
    at::Tensor actions = at::randn({3, 12, kD});
    at::Tensor fs = at::tensor({12.0, 12.0, 24.0});
    CatOutput out = model->forward(actions, fs);
    CatLoss loss = cat_loss(c, out.reconstruction, out.latents, actions);
    ASSERT_TRUE(loss.total.isfinite().item<bool>()) << "switch " << i;
    loss.total.backward();
    double grad = 0;
    for (const auto& p : model->parameters()) {
      if (p.grad().defined()) grad += p.grad().abs().sum().item<double>();
    }
    EXPECT_GT(grad, 0.0) << "switch " << i;
  }
}

// Batch-1 decodes without grad reuse the inputs of the previous call (same n, rate and
// weights): they equal the batched computation, follow a new rate or length, and a changed
// weight is seen at the next call. Each position encoding and switch the inputs depend on.
TEST_F(CatModelTest, CachedBatchOneDecodeInputsFollowRateLengthAndWeights) {
  std::vector<std::function<void(CatConfig&)>> variants = {
      [](CatConfig&) {},
      [](CatConfig& c) { c.pos_encoding = PosEncoding::kLearned; },
      [](CatConfig& c) { c.freq_conditioning = false; },
      [](CatConfig& c) { c.query_time_embedding = false; },
      [](CatConfig& c) { c.latent_span_s = 1.0; },
  };
  for (size_t i = 0; i < variants.size(); ++i) {
    CatConfig c = tiny_config();
    variants[i](c);
    CatModel model(c);
    at::Tensor z = at::randn({1, c.num_latents, kD});
    // With grad mode on the inputs are computed every call (the reference figures).
    const auto fresh = [&](double fs, int64_t n) {
      return model->decode(z, at::tensor({fs}), n).detach();
    };
    at::Tensor a = fresh(20.0, 9), b = fresh(40.0, 9), c9 = fresh(20.0, 12);
    at::NoGradGuard no_grad;
    for (int repeat = 0; repeat < 2; ++repeat) {
      EXPECT_TRUE(at::allclose(model->decode(z, at::tensor({20.0}), 9), a, 1e-6, 1e-6)) << i;
    }
    EXPECT_TRUE(at::allclose(model->decode(z, at::tensor({40.0}), 9), b, 1e-6, 1e-6)) << i;
    EXPECT_TRUE(at::allclose(model->decode(z, at::tensor({20.0}), 12), c9, 1e-6, 1e-6)) << i;
    // A weight the cached inputs depend on changes in place (as an optimizer step does).
    model->named_parameters()["query"].add_(0.5);
    at::Tensor after = model->decode(z, at::tensor({20.0}), 12);
    EXPECT_FALSE(at::allclose(after, c9, 1e-3, 1e-3)) << i;
    {
      at::AutoGradMode grad(true);
      EXPECT_TRUE(at::allclose(after, fresh(20.0, 12), 1e-6, 1e-6)) << i;
    }
  }
}

TEST_F(CatModelTest, LatentAnchorsActOnlyThroughTheirRotation) {
  // Same weights, latents anchored over 1 s, over a vanishing span (rotation ~0: the same as no
  // anchors) and not at all.
  auto model_with_span = [](double span) {
    torch::manual_seed(3);
    CatConfig c = tiny_config();
    c.latent_span_s = span;
    return CatModel(c);
  };
  CatModel plain = model_with_span(0.0), vanishing = model_with_span(1e-9),
           anchored = model_with_span(1.0);
  at::Tensor actions = at::randn({2, 10, kD});
  at::Tensor fs = at::tensor({10.0, 20.0});
  at::Tensor z = plain->encode(actions, fs);
  EXPECT_TRUE(at::allclose(vanishing->encode(actions, fs), z, 1e-5, 1e-6));
  EXPECT_FALSE(at::allclose(anchored->encode(actions, fs), z, 1e-3, 1e-3));
  EXPECT_TRUE(at::allclose(vanishing->decode(z, fs, 10), plain->decode(z, fs, 10), 1e-5, 1e-6));
  EXPECT_FALSE(at::allclose(anchored->decode(z, fs, 10), plain->decode(z, fs, 10), 1e-3, 1e-3));
  // Anchored decode at the step times is decode.
  at::Tensor ts = at::arange(10, at::kFloat).unsqueeze(0) / fs.unsqueeze(1);
  EXPECT_TRUE(
      at::allclose(anchored->decode(z, fs, 10), anchored->decode_at(z, ts, fs), 1e-6, 1e-7));
}

TEST_F(CatModelTest, FrequencyConditioningMakesTheRateVisible) {
  CatModel model(tiny_config());
  at::Tensor actions = at::randn({1, 10, kD});
  at::Tensor z1 = model->encode(actions, at::tensor({10.0}));
  at::Tensor z2 = model->encode(actions, at::tensor({20.0}));
  EXPECT_FALSE(at::allclose(z1, z2));
}

TEST_F(CatModelTest, BadArgumentsThrowTrajcatError) {
  CatModel model(tiny_config());
  at::Tensor actions = at::randn({2, 10, kD});
  at::Tensor fs = at::tensor({10.0, 20.0});
  at::Tensor z = model->encode(actions, fs);
  EXPECT_THROW(model->encode(at::randn({2, 10, kD + 1}), fs), Error);  // action dim
  EXPECT_THROW(model->encode(at::randn({2, 0, kD}), fs), Error);       // N = 0
  EXPECT_THROW(model->encode(at::randn({10, kD}), at::tensor({10.0})), Error);
  EXPECT_THROW(model->encode(actions, at::tensor({10.0})), Error);       // batch of fs
  EXPECT_THROW(model->encode(actions, at::tensor({10.0, 0.0})), Error);  // fs = 0
  EXPECT_THROW(model->encode(actions, at::tensor({-5.0, 10.0})), Error);
  EXPECT_THROW(model->encode(actions, at::tensor({NAN, 10.0})), Error);
  EXPECT_THROW(model->encode(actions, fs, at::ones({2, 9}, at::kBool)), Error);  // mask
  EXPECT_THROW(model->encode(actions, fs, at::ones({3, 10}, at::kBool)), Error);
  EXPECT_THROW(model->decode(z, fs, 0), Error);                          // N = 0
  EXPECT_THROW(model->decode(z, at::tensor({10.0}), 5), Error);          // batch
  EXPECT_THROW(model->decode(z.narrow(1, 0, 3), fs, 5), Error);          // K
  EXPECT_THROW(model->decode(at::randn({2, 4, kD + 2}), fs, 5), Error);  // D_z
  EXPECT_THROW(model->decode(z, at::tensor({10.0, -1.0}), 5), Error);
  EXPECT_THROW(model->decode_at(z, at::rand({3, 5}), fs), Error);  // batch
  EXPECT_THROW(model->decode_at(z, at::rand({2, 0}), fs), Error);  // N = 0
  EXPECT_THROW(model->decode_at(z, at::full({2, 3}, INFINITY), fs), Error);
  CatConfig c = tiny_config();
  c.num_latents = 0;
  EXPECT_THROW(CatModel{c}, Error);
  CatConfig unset = CatConfig::preset("tiny");
  EXPECT_THROW(CatModel{unset}, Error);  // action_dim unset
  CatConfig learned = tiny_config();
  learned.pos_encoding = PosEncoding::kLearned;
  learned.max_length = 8;
  CatModel short_model(learned);
  EXPECT_THROW(short_model->encode(actions, fs), Error);  // 10 steps > max_length 8
}

}  // namespace
}  // namespace trajcat::codec
