// Training the CAT tokenizer end to end on synthetic data: checkpoints, corruption rejection,
// exact resume, the learning-rate schedule and the tokenizer's inference API.

#include "trajcat/codec/cat_trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "support/test_support.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat::codec {
namespace {

/// Smooth 3-D trajectories (sums of slow sinusoids), 8 episodes at 20 Hz.
std::string write_synthetic_dataset(const std::string& path) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  data::Dataset ds;
  for (int e = 0; e < 8; ++e) {
    data::Episode ep;
    ep.fs = 20.0;
    ep.index = e;
    ep.actions = data::Array2f(60 + 5 * e, 3);
    for (int d = 0; d < 3; ++d) {
      float f = 0.2f + 0.6f * u(rng), ph = 6.28f * u(rng), amp = 0.5f + u(rng);
      for (int64_t t = 0; t < ep.actions.rows; ++t) {
        ep.actions.at(t, d) = amp * std::sin(6.2832f * f * static_cast<float>(t) / 20.0f + ph);
      }
    }
    ds.episodes.push_back(std::move(ep));
  }
  data::save_dataset(ds, path);
  return path;
}

CatTrainOptions tiny_options(const testing::ScratchDir& dir) {
  CatTrainOptions o;
  o.data = {write_synthetic_dataset(dir.file("synthetic.hdf5"))};
  o.out = dir.file("cat.ckpt");
  o.preset = "tiny";
  o.fs_mix = {10, 20};
  o.steps = 24;
  o.batch = 8;
  o.lr = 3e-3;
  o.warmup = 4;
  o.episodes = "0-5";
  o.val_episodes = "6-7";
  o.val_every = 12;
  o.checkpoint_every = 12;
  o.threads = 2;
  o.quiet = true;
  return o;
}

TEST(CatTrainerTest, LearningRateWarmsUpThenDecaysToMinimum) {
  CatTrainOptions o;
  o.steps = 1000;
  o.warmup = 100;
  o.lr = 1e-3;
  o.lr_min = 1e-5;
  EXPECT_NEAR(cat_learning_rate(o, 0), 1e-5, 1e-12);
  EXPECT_NEAR(cat_learning_rate(o, 99), 1e-3, 1e-12);
  EXPECT_NEAR(cat_learning_rate(o, 100), 1e-3, 1e-12);
  EXPECT_NEAR(cat_learning_rate(o, 550), 0.5 * (1e-3 + 1e-5), 1e-9);
  EXPECT_NEAR(cat_learning_rate(o, 1000), 1e-5, 1e-12);
  EXPECT_GT(cat_learning_rate(o, 300), cat_learning_rate(o, 301));
}

TEST(CatTrainerTest, TrainsWritesCheckpointMetricsAndLoads) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  CatTrainResult r = train_cat(o);
  EXPECT_EQ(r.step, 24);
  ASSERT_TRUE(r.last_validation.is_array());
  EXPECT_EQ(r.last_validation.size(), 2u);  // 10 and 20 Hz
  EXPECT_TRUE(std::filesystem::exists(dir.file("cat.metrics.jsonl")));
  LoadedCat loaded = load_cat_checkpoint(o.out);
  EXPECT_EQ(loaded.config.action_dim, 3);
  EXPECT_EQ(loaded.training["step"], 24);
  EXPECT_TRUE(loaded.optimizer_state.has_value());
  EXPECT_GT(loaded.parameter_count, 1000);
  // The measured recipe (docs/tokenizer.md "Defaults"): unnormalized latents, anchored over
  // the 1 s window, no log(fs) embedding.
  EXPECT_EQ(loaded.config.latent_norm, LatentNorm::kNone);
  EXPECT_DOUBLE_EQ(loaded.config.latent_span_s, 1.0);
  EXPECT_FALSE(loaded.config.freq_conditioning);
}

TEST(CatTrainerTest, RecipeDefaultsYieldToOverridesAndFixedChunks) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  o.steps = 2;
  o.val_episodes.clear();
  o.config_overrides = {{"freq_conditioning", true}, {"latent_span_s", 0.0}};
  train_cat(o);
  LoadedCat paper = load_cat_checkpoint(o.out);
  EXPECT_TRUE(paper.config.freq_conditioning);
  EXPECT_DOUBLE_EQ(paper.config.latent_span_s, 0.0);
  // A fixed-step chunk spans another time at every rate: no anchors.
  o.config_overrides = nlohmann::json::object();
  o.chunk = 8;
  o.out = dir.file("chunk.ckpt");
  train_cat(o);
  EXPECT_DOUBLE_EQ(load_cat_checkpoint(o.out).config.latent_span_s, 0.0);
}

TEST(CatTrainerTest, HeldOutDataCanBeOtherFiles) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  o.steps = 4;
  o.val_every = 4;
  o.val_data = {write_synthetic_dataset(dir.file("other.hdf5"))};
  o.val_episodes = "0-2";
  o.fs_mix = {};
  CatTrainResult r = train_cat(o);
  ASSERT_TRUE(r.last_validation.is_array());
  ASSERT_EQ(r.last_validation.size(), 1u);  // native 20 Hz only
  EXPECT_EQ(r.last_validation[0]["fs"], 20.0);
  EXPECT_GT(r.last_validation[0]["chunks"].get<int64_t>(), 0);
}

TEST(CatTrainerTest, CorruptedCheckpointIsRejected) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  o.steps = 2;
  train_cat(o);
  std::string bytes = read_file(o.out);
  for (size_t at : {bytes.size() / 3, bytes.size() / 2, bytes.size() - 20}) {
    std::string bad = bytes;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    write_file_atomic(dir.file("bad.ckpt"), bad);
    EXPECT_THROW(load_cat_checkpoint(dir.file("bad.ckpt")), Error) << at;
  }
  write_file_atomic(dir.file("short.ckpt"), bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(load_cat_checkpoint(dir.file("short.ckpt")), Error);
}

TEST(CatTrainerTest, ResumeMatchesTrainingStraightThrough) {
  testing::ScratchDir straight_dir, resumed_dir;
  CatTrainOptions straight = tiny_options(straight_dir);
  straight.augment_scale = 0.5;  // its draws, like the shift's, are fixed by (seed, step)
  train_cat(straight);

  CatTrainOptions interrupted = tiny_options(resumed_dir);
  interrupted.augment_scale = 0.5;
  interrupted.stop_at = 10;
  EXPECT_EQ(train_cat(interrupted).step, 10);
  CatTrainOptions resumed = tiny_options(resumed_dir);
  resumed.augment_scale = 0.5;
  resumed.resume = true;
  EXPECT_EQ(train_cat(resumed).step, 24);

  LoadedCat a = load_cat_checkpoint(straight.out);
  LoadedCat b = load_cat_checkpoint(resumed.out);
  auto pa = a.model->named_parameters();
  auto pb = b.model->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& p : pa) {
    EXPECT_TRUE(at::equal(p.value(), pb[p.key()])) << p.key() << " differs after resume";
  }
  EXPECT_EQ(a.training["sampler_state"], b.training["sampler_state"]);
}

TEST(CatTrainerTest, WeightAverageIsTheCheckpointsModelAndResumesExactly) {
  testing::ScratchDir straight_dir, resumed_dir, plain_dir;
  CatTrainOptions straight = tiny_options(straight_dir);
  straight.ema = 0.9;
  const CatTrainResult r = train_cat(straight);
  LoadedCat a = load_cat_checkpoint(straight.out);
  ASSERT_FALSE(a.training_model.is_empty());
  EXPECT_EQ(a.training["options"]["ema"], 0.9);

  // "model" is the average, not the optimizer's weights; validation measured the average.
  bool differs = false;
  for (const auto& p : a.model->named_parameters()) {
    differs = differs || !at::equal(p.value(), a.training_model->named_parameters()[p.key()]);
  }
  EXPECT_TRUE(differs) << "the checkpoint's model should be the average";
  EXPECT_TRUE(r.last_validation.is_array());

  // Interrupted and resumed: both the average and the optimizer's weights continue exactly.
  CatTrainOptions interrupted = tiny_options(resumed_dir);
  interrupted.ema = 0.9;
  interrupted.stop_at = 12;
  train_cat(interrupted);
  CatTrainOptions resumed = interrupted;
  resumed.stop_at = 0;
  resumed.resume = true;
  EXPECT_EQ(train_cat(resumed).step, 24);
  LoadedCat b = load_cat_checkpoint(resumed.out);
  for (const auto& p : a.model->named_parameters()) {
    EXPECT_TRUE(at::equal(p.value(), b.model->named_parameters()[p.key()])) << p.key();
  }
  ASSERT_FALSE(b.training_model.is_empty());
  for (const auto& p : a.training_model->named_parameters()) {
    EXPECT_TRUE(at::equal(p.value(), b.training_model->named_parameters()[p.key()])) << p.key();
  }

  // A run without averaging cannot resume with it (the identity differs), and a checkpoint
  // without the optimizer's weights cannot continue an averaged run.
  CatTrainOptions plain = tiny_options(plain_dir);
  plain.stop_at = 12;
  train_cat(plain);
  plain.ema = 0.9;
  plain.resume = true;
  EXPECT_THROW(train_cat(plain), Error);
  CatTrainOptions bad = tiny_options(plain_dir);
  bad.ema = 1.0;
  EXPECT_NE(testing::error_of([&] { bad.validate(); }).find("--ema 1"), std::string::npos);
}

TEST(CatTrainerTest, ResumeRefusesOtherSettings) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  o.steps = 2;
  train_cat(o);
  CatTrainOptions other = tiny_options(dir);
  other.steps = 4;
  other.batch = 4;
  other.resume = true;
  EXPECT_THROW(train_cat(other), Error);
}

TEST(CatTrainerTest, BadOptionsAreClearErrors) {
  CatTrainOptions o;
  EXPECT_THROW(o.validate(), Error);  // no data
  o.data = {"x.hdf5"};
  o.fs_mix = {10, -1};
  EXPECT_THROW(o.validate(), Error);
  o.fs_mix = {};
  o.steps = 0;
  EXPECT_THROW(o.validate(), Error);
  o.steps = 10;
  o.window_s = 0;
  EXPECT_THROW(o.validate(), Error);
}

TEST(CatTokenizerTest, EncodesAndDecodesAtAnyRateInDataUnits) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny_options(dir);
  train_cat(o);
  CatTokenizer cat = CatTokenizer::load(o.out);
  EXPECT_EQ(cat.steps_for(20.0), 20);
  EXPECT_EQ(cat.steps_for(16.7), 17);
  data::Array2f chunk(20, 3);
  for (int64_t t = 0; t < 20; ++t) {
    for (int d = 0; d < 3; ++d) chunk.at(t, d) = 0.3f * std::sin(0.2f * static_cast<float>(t) + d);
  }
  at::Tensor z = cat.encode(chunk, 20.0);
  EXPECT_EQ(z.sizes(), (at::IntArrayRef{4, 3}));
  data::Array2f a40 = cat.decode(z, 40.0, 40);
  EXPECT_EQ(a40.rows, 40);
  EXPECT_EQ(a40.cols, 3);
  data::Array2f at_times = cat.decode_at(z, {0.0, 0.25, 0.5}, 20.0);
  EXPECT_EQ(at_times.rows, 3);
  // decode at the training rate equals decode_at the step times.
  data::Array2f a20 = cat.decode(z, 20.0, 20);
  std::vector<double> steps;
  for (int t = 0; t < 20; ++t) steps.push_back(t / 20.0);
  data::Array2f same = cat.decode_at(z, steps, 20.0);
  for (size_t i = 0; i < a20.values.size(); ++i) EXPECT_NEAR(a20.values[i], same.values[i], 1e-5);

  EXPECT_THROW(cat.encode(chunk, 0.0), Error);
  EXPECT_THROW(cat.encode(data::Array2f(20, 5), 20.0), Error);
  EXPECT_THROW(cat.decode(z, 20.0, 0), Error);
  EXPECT_THROW(cat.decode(at::zeros({4, 7}), 20.0, 10), Error);
  EXPECT_THROW(cat.decode_at(z, {}, 20.0), Error);
}

}  // namespace
}  // namespace trajcat::codec
