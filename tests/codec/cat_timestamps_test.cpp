// CAT at the steps' actual times: encode_at / forward with timestamps in the model and the
// tokenizer, against the uniform path (times i / fs must give the same latents).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <ATen/ATen.h>
#include <torch/autograd.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "support/jittered_log.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/chunk_tensors.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

constexpr int64_t kD = 3;

CatConfig tiny_config(PosEncoding pos = PosEncoding::kFrope) {
  CatConfig c = CatConfig::preset("tiny");
  c.action_dim = kD;
  c.pos_encoding = pos;
  return c;
}

/// Step times i / fs of a [B, n] batch, in double then float like a caller would pass them.
at::Tensor uniform_times(int64_t n, const at::Tensor& fs) {
  return (at::arange(n, at::kDouble).unsqueeze(0) / fs.to(at::kDouble).unsqueeze(1)).to(at::kFloat);
}

class CatTimestampsTest : public ::testing::TestWithParam<PosEncoding> {
 protected:
  void SetUp() override {
    at::set_num_threads(1);
    torch::manual_seed(0);
  }
};

TEST_P(CatTimestampsTest, UniformTimesGiveTheSameLatents) {
  CatModel model(tiny_config(GetParam()));
  model->eval();
  torch::NoGradGuard no_grad;
  at::Tensor actions = at::randn({3, 20, kD});
  at::Tensor fs = at::tensor({20.0, 10.0, 33.3}, at::kFloat);
  at::Tensor mask = at::ones({3, 20}, at::kBool);
  mask[2].narrow(0, 15, 5).fill_(false);
  at::Tensor z = model->encode(actions, fs, mask);
  at::Tensor times = uniform_times(20, fs);
  EXPECT_TRUE(at::allclose(model->encode_at(actions, times, fs, mask), z, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(model->encode(actions, fs, mask, times), z, 1e-5, 1e-6));
  // Only differences matter: an offset (a log's own clock) gives the same latents.
  EXPECT_TRUE(at::allclose(model->encode_at(actions, times + 2.5, fs, mask), z, 1e-4, 1e-5));
  // forward with times decodes at those times.
  CatOutput with = model->forward(actions, fs, mask, times);
  CatOutput without = model->forward(actions, fs, mask);
  EXPECT_TRUE(at::allclose(with.latents, without.latents, 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(with.reconstruction, without.reconstruction, 1e-4, 1e-5));
}

TEST_P(CatTimestampsTest, IrregularTimesMoveTheLatents) {
  CatModel model(tiny_config(GetParam()));
  model->eval();
  torch::NoGradGuard no_grad;
  at::Tensor actions = at::randn({1, 40, kD});
  at::Tensor fs = at::tensor({20.0}, at::kFloat);
  std::vector<double> jittered = testing::jittered_times(40, 5, 0.0);
  for (double& t : jittered) t *= 50.0;  // 1 kHz jitter pattern scaled to a 20 Hz log
  at::Tensor times = at::tensor(jittered, at::kDouble).to(at::kFloat).unsqueeze(0);
  at::Tensor z_uniform = model->encode(actions, fs);
  at::Tensor z_jittered = model->encode_at(actions, times, fs);
  EXPECT_GT((z_uniform - z_jittered).abs().max().item<double>(), 1e-3);
  CatOutput out = model->forward(actions, fs, {}, times);
  EXPECT_TRUE(
      at::allclose(out.reconstruction, model->decode_at(z_jittered, times, fs), 1e-5, 1e-6));
}

INSTANTIATE_TEST_SUITE_P(Positions, CatTimestampsTest,
                         ::testing::Values(PosEncoding::kFrope, PosEncoding::kLearned),
                         [](const auto& info) {
                           return info.param == PosEncoding::kFrope ? "frope" : "learned";
                         });

TEST(CatTimestampsErrorsTest, BadTimestampsAreErrors) {
  torch::manual_seed(0);
  CatModel model(tiny_config());
  at::Tensor actions = at::randn({2, 10, kD});
  at::Tensor fs = at::tensor({10.0, 10.0}, at::kFloat);
  EXPECT_THROW(model->encode_at(actions, at::zeros({2, 9}), fs), Error);
  EXPECT_THROW(model->encode_at(actions, at::zeros({1, 10}), fs), Error);
  EXPECT_THROW(model->encode_at(actions, at::zeros({2, 10}, at::kLong), fs), Error);
  EXPECT_THROW(model->encode_at(actions, at::Tensor(), fs), Error);
  at::Tensor nan = uniform_times(10, fs);
  nan[1][3] = std::numeric_limits<float>::quiet_NaN();
  try {
    model->encode_at(actions, nan, fs);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("timestamps must be finite"), std::string::npos);
  }
}

/// An untrained tokenizer with identity-like normalization statistics of a few random arrays.
CatTokenizer untrained_tokenizer() {
  torch::manual_seed(1);
  LoadedCat loaded;
  loaded.config = tiny_config();
  loaded.model = CatModel(loaded.config);
  data::Array2f sample(50, kD);
  for (size_t i = 0; i < sample.values.size(); ++i) {
    sample.values[i] = static_cast<float>(std::sin(0.37 * static_cast<double>(i)));
  }
  loaded.normalizer = data::Normalizer::fit(std::vector<const data::Array2f*>{&sample});
  return CatTokenizer(std::move(loaded));
}

TEST(CatTokenizerTimestampsTest, EncodeAtMatchesEncodeOnUniformTimes) {
  CatTokenizer cat = untrained_tokenizer();
  data::Array2f chunk(25, kD);
  for (int64_t t = 0; t < 25; ++t) {
    for (int64_t d = 0; d < kD; ++d) chunk.at(t, d) = static_cast<float>(std::cos(0.2 * t + d));
  }
  at::Tensor z = cat.encode(chunk, 25.0);
  std::vector<double> times;
  for (int t = 0; t < 25; ++t) times.push_back(1.7e9 + t / 25.0);  // epoch seconds
  EXPECT_TRUE(at::allclose(cat.encode_at(chunk, times, 25.0), z, 1e-4, 1e-5));
  std::vector<double> jittered = testing::jittered_times(25, 2, 0.0);
  for (double& t : jittered) t *= 40.0;  // nominal 1 / 25 s steps with 1 kHz-style jitter
  EXPECT_FALSE(at::allclose(cat.encode_at(chunk, jittered, 25.0), z, 1e-4, 1e-5));

  EXPECT_THROW(cat.encode_at(chunk, std::vector<double>(24, 0.0), 25.0), Error);
  times[3] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(cat.encode_at(chunk, times, 25.0), Error);
  EXPECT_THROW(cat.encode_at(chunk, jittered, 0.0), Error);
}

TEST(CatTokenizerTimestampsTest, TimedChunkBatchesBecomeTimeTensors) {
  data::Episode e;
  e.timestamps = testing::jittered_times(30);
  e.fs = 1000;
  e.actions = data::Array2f(30, kD, 0.25f);
  data::ChunkBatch batch = data::make_batch({data::extract_chunk(e, 3, 10)});
  CatTokenizer cat = untrained_tokenizer();
  ChunkTensors t = to_tensors(batch, cat.normalizer());
  ASSERT_TRUE(t.times.defined());
  EXPECT_EQ(t.times.sizes(), (at::IntArrayRef{1, 10}));
  EXPECT_NEAR(t.times[0][4].item<double>(), e.timestamps[7] - e.timestamps[3], 1e-7);
  data::Episode plain = e;
  plain.timestamps.clear();
  EXPECT_FALSE(to_tensors(data::make_batch({data::extract_chunk(plain, 0, 10)}), cat.normalizer())
                   .times.defined());
}

}  // namespace
}  // namespace trajcat::codec
