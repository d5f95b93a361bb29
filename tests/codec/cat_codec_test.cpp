// CAT behind ActionCodec: fit on an in-memory dataset, code shapes at several rates, save/load
// equality, loading a plain tokenizer checkpoint, and the in-memory train_cat entry point.

#include "trajcat/codec/cat_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <ATen/ATen.h>
#include <torch/utils.h>

#include "support/test_support.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
// The registry hooks of src/codec/codec_factories.h (src/ is not on the tests' include path).
std::unique_ptr<ActionCodec> make_cat_codec(const nlohmann::json& options);
std::unique_ptr<ActionCodec> load_cat_codec(const CheckpointReader& reader);
namespace {

constexpr int64_t kDim = 3;
const double kRates[] = {10.0, 16.7, 25.0, 50.0};

/// Smooth 3-D trajectories, 3 s episodes at each test rate.
data::Dataset synthetic_dataset(uint32_t seed, int episodes_per_rate) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  data::Dataset ds;
  for (double fs : kRates) {
    for (int e = 0; e < episodes_per_rate; ++e) {
      data::Episode ep;
      ep.fs = fs;
      ep.index = static_cast<int64_t>(ds.episodes.size());
      ep.actions = data::Array2f(static_cast<int64_t>(std::lround(3.0 * fs)), kDim);
      for (int d = 0; d < kDim; ++d) {
        const float f = 0.2f + 0.6f * u(rng), ph = 6.28f * u(rng), amp = 0.5f + u(rng);
        for (int64_t t = 0; t < ep.actions.rows; ++t) {
          const float s = static_cast<float>(static_cast<double>(t) / fs);
          ep.actions.at(t, d) = amp * std::sin(6.2832f * f * s + ph);
        }
      }
      ds.episodes.push_back(std::move(ep));
    }
  }
  return ds;
}

CatCodecOptions tiny_options() {
  CatCodecOptions o;
  o.preset = "tiny";
  o.num_latents = 4;
  o.lr = 3e-3;
  o.warmup = 5;
  return o;
}

class CatCodecTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    data_ = new data::Dataset(synthetic_dataset(1, 3));
    work_ = new testing::ScratchDir();
    data::ChunkSampler chunks(*data_, {}, 0);
    codec_ = new CatCodec(tiny_options());
    FitOptions f;
    f.steps = 50;
    f.batch = 8;
    f.seed = 3;
    f.threads = 1;
    f.quiet = true;
    f.work_dir = work_->file("fit");
    codec_->fit(chunks, f);
  }
  static void TearDownTestSuite() {
    delete codec_;
    delete work_;
    delete data_;
  }

  static data::Dataset* data_;
  static testing::ScratchDir* work_;
  static CatCodec* codec_;
};

data::Dataset* CatCodecTest::data_ = nullptr;
testing::ScratchDir* CatCodecTest::work_ = nullptr;
CatCodec* CatCodecTest::codec_ = nullptr;

TEST_F(CatCodecTest, FitsAndRoundTripsShapesAtEveryRate) {
  const CatCodec& cat = *codec_;
  EXPECT_TRUE(cat.fitted());
  EXPECT_EQ(cat.name(), "cat");
  EXPECT_FALSE(cat.discrete());
  EXPECT_EQ(cat.label(), "cat K=4");
  EXPECT_EQ(cat.action_dim(), kDim);
  EXPECT_EQ(cat.tokenizer().config().latent_norm, LatentNorm::kNone);  // the recipe
  EXPECT_EQ(cat.tokenizer().training()["step"], 50);
  EXPECT_TRUE(std::filesystem::exists(work_->file("fit/cat.ckpt")));
  for (double fs : kRates) {
    const int64_t n = std::lround(fs);
    const data::Episode* ep = nullptr;
    for (const auto& e : data_->episodes) {
      if (e.fs == fs) ep = &e;
    }
    ASSERT_NE(ep, nullptr);
    data::Chunk c = data::extract_chunk(*ep, 2, n);
    Code code = cat.encode(c.actions, fs);
    EXPECT_FALSE(code.discrete());
    EXPECT_EQ(code.shape, (std::vector<int64_t>{4, kDim}));
    EXPECT_EQ(code.size(), 4 * kDim);
    EXPECT_EQ(cat.code_size(fs, n), 4.0 * kDim);
    for (int64_t m : {n, 2 * n}) {
      data::Array2f back = cat.decode(code, fs, m);
      EXPECT_EQ(back.rows, m);
      EXPECT_EQ(back.cols, kDim);
      for (float v : back.values) EXPECT_TRUE(std::isfinite(v));
    }
  }
}

TEST_F(CatCodecTest, SaveLoadGivesIdenticalOutput) {
  CheckpointWriter writer;
  codec_->save_state(writer);
  std::unique_ptr<ActionCodec> loaded =
      load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "cat-in-memory"));
  ASSERT_TRUE(loaded->fitted());
  EXPECT_EQ(loaded->name(), "cat");
  EXPECT_EQ(loaded->options(), codec_->options());
  for (const auto& ep : data_->episodes) {
    const int64_t n = std::lround(ep.fs);
    data::Chunk c = data::extract_chunk(ep, 0, n);
    Code a = codec_->encode(c.actions, ep.fs);
    Code b = loaded->encode(c.actions, ep.fs);
    EXPECT_EQ(a.values, b.values);
    EXPECT_EQ(codec_->decode(a, ep.fs, n).values, loaded->decode(b, ep.fs, n).values);
  }
  // Through a file written by ActionCodec::save().
  testing::ScratchDir dir;
  codec_->save(dir.file("cat.codec"));
  auto from_file = load_cat_codec(CheckpointReader::open(dir.file("cat.codec")));
  data::Chunk c = data::extract_chunk(data_->episodes[0], 0, 10);
  EXPECT_EQ(from_file->encode(c.actions, 10.0).values, codec_->encode(c.actions, 10.0).values);
}

/// Runs `call` and expects a trajcat::Error whose message contains `needle`.
template <class Call>
void expect_error_containing(Call&& call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "expected trajcat::Error mentioning " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

/// Mean squared error of the codec's round trip over every full 1 s window of the data.
double round_trip_mse(const ActionCodec& codec, const data::Dataset& ds) {
  double sum = 0.0;
  int64_t count = 0;
  for (const auto& ep : ds.episodes) {
    const int64_t n = std::lround(ep.fs);
    for (int64_t start = 0; start + n <= ep.actions.rows; start += n) {
      data::Chunk c = data::extract_chunk(ep, start, n);
      data::Array2f back = codec.decode(codec.encode(c.actions, ep.fs), ep.fs, n);
      for (size_t i = 0; i < back.values.size(); ++i) {
        const double e = back.values[i] - c.actions.values[i];
        sum += e * e;
        ++count;
      }
    }
  }
  return sum / static_cast<double>(count);
}

TEST_F(CatCodecTest, LatentRefinementIsAnInferenceOptionThatLowersTheError) {
  testing::ScratchDir dir;
  codec_->save(dir.file("cat.codec"));
  auto refined = load_cat_codec(CheckpointReader::open(dir.file("cat.codec")));
  const data::Dataset held_out = synthetic_dataset(7, 1);  // motions the fit never saw
  const double before = round_trip_mse(*refined, held_out);
  refined->set_inference_options({{"refine_steps", 15}});
  EXPECT_EQ(refined->label(), "cat K=4 refine=15");
  EXPECT_EQ(refined->options()["refine_steps"], 15);
  EXPECT_EQ(refined->options()["refine_lr"], 0.05);
  const double after = round_trip_mse(*refined, held_out);
  EXPECT_LT(after, 0.95 * before) << before << " → " << after;
  // Decoding is unchanged: the same code decodes to the same actions.
  data::Chunk c = data::extract_chunk(held_out.episodes.front(), 0, 10);
  const Code code = refined->encode(c.actions, 10.0);
  EXPECT_EQ(refined->decode(code, 10.0, 10).values, codec_->decode(code, 10.0, 10).values);
  // Saved and loaded with it; only inference options can be set this way.
  refined->save(dir.file("refined.codec"));
  EXPECT_EQ(load_cat_codec(CheckpointReader::open(dir.file("refined.codec")))->label(),
            "cat K=4 refine=15");
  expect_error_containing(
      [&] {
        refined->set_inference_options({{"preset", "paper"}});
      },
      "'preset' cannot be set on a fitted codec");
  expect_error_containing(
      [&] {
        refined->set_inference_options({{"refine_steps", -1}});
      },
      "refine_steps");
  EXPECT_EQ(refined->label(), "cat K=4 refine=15");  // unchanged by the refused calls
  refined->set_inference_options({{"refine_steps", 0}});
  EXPECT_EQ(refined->encode(c.actions, 10.0).values, codec_->encode(c.actions, 10.0).values);
  auto dct = make_codec("dct", {{"coefficients", 4}});
  dct->set_inference_options(nlohmann::json::object());
  expect_error_containing(
      [&] {
        dct->set_inference_options({{"refine_steps", 5}});
      },
      "dct: 'refine_steps' cannot be set");
}

TEST_F(CatCodecTest, BadCodesAndArgumentsThrow) {
  const CatCodec& cat = *codec_;
  data::Chunk c = data::extract_chunk(data_->episodes[0], 0, 10);
  Code code = cat.encode(c.actions, 10.0);
  Code tokens;
  tokens.tokens = {1, 2, 3};
  EXPECT_THROW(cat.decode(tokens, 10.0, 10), Error);
  Code short_code = code;
  short_code.values.pop_back();
  EXPECT_THROW(cat.decode(short_code, 10.0, 10), Error);
  Code wrong_shape = code;
  wrong_shape.shape = {kDim, 4};
  EXPECT_THROW(cat.decode(wrong_shape, 10.0, 10), Error);
  EXPECT_THROW(cat.decode(code, -1.0, 10), Error);
  EXPECT_THROW(cat.decode(code, 10.0, 0), Error);
  EXPECT_THROW(cat.encode(data::Array2f(10, 2), 10.0), Error);
  data::Array2f nan_chunk = c.actions;
  nan_chunk.at(1, 1) = std::nanf("");
  EXPECT_THROW(cat.encode(nan_chunk, 10.0), Error);

  CatCodec unfitted(tiny_options());
  EXPECT_FALSE(unfitted.fitted());
  EXPECT_THROW(unfitted.encode(c.actions, 10.0), Error);
  CheckpointWriter writer;
  EXPECT_THROW(unfitted.save_state(writer), Error);
}

TEST(CatCodecLoadTest, LoadsPlainTokenizerCheckpoint) {
  testing::ScratchDir dir;
  torch::manual_seed(4);
  CatConfig config = CatConfig::preset("tiny");
  config.action_dim = kDim;
  config.num_latents = 3;
  data::Dataset ds = synthetic_dataset(2, 1);
  data::Normalizer normalizer = data::Normalizer::fit(ds);
  CatModel model(config);
  const std::string path = dir.file("plain.ckpt");
  save_cat_checkpoint(path, config, normalizer, model, nullptr,
                      {{"step", 0}, {"window_s", 1.0}, {"options", {{"preset", "tiny"}}}});

  std::unique_ptr<ActionCodec> codec = load_cat_codec(CheckpointReader::open(path));
  CatTokenizer tokenizer = CatTokenizer::load(path);
  EXPECT_EQ(codec->name(), "cat");
  EXPECT_EQ(codec->label(), "cat K=3");
  EXPECT_EQ(codec->options()["preset"], "tiny");
  EXPECT_EQ(codec->options()["num_latents"], 3);
  data::Chunk c = data::extract_chunk(ds.episodes[1], 0, 17);
  Code code = codec->encode(c.actions, 16.7);
  at::Tensor z = tokenizer.encode(c.actions, 16.7);
  ASSERT_EQ(code.shape, (std::vector<int64_t>{3, kDim}));
  EXPECT_TRUE(at::equal(at::tensor(code.values).view({3, kDim}), z));
  EXPECT_EQ(codec->decode(code, 25.0, 25).values, tokenizer.decode(z, 25.0, 25).values);

  // Its options rebuild the same model config.
  auto& cat = static_cast<CatCodec&>(*codec);
  EXPECT_EQ(cat.cat_options().resolved_config(kDim).to_json(), config.to_json());
  // And it saves as a codec file that loads again.
  CheckpointWriter writer;
  cat.save_state(writer);
  auto again = load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "again"));
  EXPECT_EQ(again->encode(c.actions, 16.7).values, code.values);
}

TEST(CatCodecLoadTest, MalformedRecordedRecipeIsAnErrorNotTheDefaults) {
  testing::ScratchDir dir;
  CatConfig config = CatConfig::preset("tiny");
  config.action_dim = kDim;
  data::Normalizer normalizer = data::Normalizer::fit(synthetic_dataset(2, 1));
  CatModel model(config);
  const std::vector<std::pair<nlohmann::json, std::string>> cases = {
      {{{"preset", "tiny"}, {"lr", "fast"}}, "'lr'"},
      {{{"preset", "no-such-preset"}}, "no-such-preset"},
      {{{"preset", 7}}, "'preset'"},
  };
  for (const auto& [options, expected] : cases) {
    const std::string path = dir.file("bad-recipe.ckpt");
    std::filesystem::remove(path);
    save_cat_checkpoint(path, config, normalizer, model, nullptr,
                        {{"step", 0}, {"window_s", 1.0}, {"options", options}});
    try {
      (void)load_cat_codec(CheckpointReader::open(path));
      ADD_FAILURE() << options.dump() << " loaded";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad-recipe.ckpt"), std::string::npos) << what;
      EXPECT_NE(what.find(expected), std::string::npos) << what;
    }
  }
}

TEST(CatCodecLoadTest, RejectsOtherCheckpoints) {
  CheckpointWriter writer;
  writer.put_json("format", {{"kind", "trajcat.something"}});
  EXPECT_THROW(load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "other")), Error);
  CheckpointWriter partial;
  partial.put_json("format", {{"kind", "trajcat.cat"}});
  partial.put_json("config", CatConfig::preset("tiny").to_json());
  EXPECT_THROW(load_cat_codec(CheckpointReader::from_bytes(partial.serialize(), "partial")), Error);
}

TEST(CatCodecOptionsTest, JsonRoundTripAndValidation) {
  CatCodecOptions o = CatCodecOptions::from_json(
      {{"preset", "tiny"}, {"num_latents", 2}, {"config", {{"latent_dim", 5}}}});
  EXPECT_EQ(o.resolved_config(3).num_latents, 2);
  EXPECT_EQ(o.resolved_config(3).latent_dim, 5);
  EXPECT_EQ(o.resolved_config(3).latent_norm, LatentNorm::kNone);
  EXPECT_EQ(CatCodecOptions::from_json(o.to_json()).to_json(), o.to_json());
  auto codec = make_cat_codec(o.to_json());
  EXPECT_EQ(codec->code_size(10.0, 10), 10.0);  // K · latent_dim, known before fit
  EXPECT_THROW(make_cat_codec({{"preset", "huge"}}), Error);
  EXPECT_THROW(make_cat_codec({{"bogus", 1}}), Error);
  EXPECT_THROW(make_cat_codec({{"config", {{"bogus", 1}}}}), Error);
  EXPECT_THROW(make_cat_codec({{"num_latents", 0}}), Error);
  EXPECT_THROW(make_cat_codec({{"lr", -1.0}}), Error);
}

TEST(CatTrainerInMemoryTest, TrainsOnEpisodesWithValidation) {
  testing::ScratchDir dir;
  CatTrainOptions o;
  o.out = dir.file("mem.ckpt");
  o.preset = "tiny";
  o.steps = 6;
  o.batch = 4;
  o.warmup = 2;
  o.val_every = 3;
  o.threads = 1;
  o.quiet = true;
  data::Dataset train = synthetic_dataset(5, 2);
  data::Dataset val = synthetic_dataset(6, 1);
  CatTrainResult r = train_cat(o, train, val);
  EXPECT_EQ(r.step, 6);
  ASSERT_TRUE(r.last_validation.is_array());
  EXPECT_EQ(r.last_validation.size(), 4u);  // one entry per rate
  LoadedCat loaded = load_cat_checkpoint(o.out);
  EXPECT_EQ(loaded.training["identity"]["memory_data"]["episodes"], 8);

  // Resume with the same episodes continues; other episodes are refused.
  CatTrainOptions more = o;
  more.resume = true;
  EXPECT_THROW(train_cat(more, synthetic_dataset(5, 1), val), Error);
  EXPECT_EQ(train_cat(more, train, val).step, 6);
  EXPECT_THROW(train_cat(o, data::Dataset{}), Error);
}

}  // namespace
}  // namespace trajcat::codec
