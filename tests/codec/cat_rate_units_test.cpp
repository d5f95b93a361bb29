// CAT with delta dimensions in per-second units (--delta-units second, data/rate_units.h): the
// normalizer is fitted on velocities, the checkpoint records the units (plain tokenizer and
// codec file), encode/decode apply them at the chunk's rate, and "step" writes what it always
// wrote.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <ATen/ATen.h>

#include "support/test_support.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_codec.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
std::unique_ptr<ActionCodec> load_cat_codec(const CheckpointReader& reader);
namespace {

using K = data::ActionKind;

/// Two delta dims (a smooth velocity recorded as per-step displacement v / fs) and a gripper,
/// 3 s episodes at each rate.
data::Dataset delta_dataset(const std::vector<double>& rates, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  data::Dataset ds;
  for (double fs : rates) {
    for (int e = 0; e < 3; ++e) {
      data::Episode ep;
      ep.fs = fs;
      ep.index = static_cast<int64_t>(ds.episodes.size());
      ep.action_kinds = {K::kDelta, K::kDelta, K::kGripper};
      ep.actions = data::Array2f(static_cast<int64_t>(std::lround(3.0 * fs)), 3);
      const float f = 0.3f + 0.5f * u(rng), ph = 6.28f * u(rng);
      for (int64_t t = 0; t < ep.actions.rows; ++t) {
        const float s = static_cast<float>(static_cast<double>(t) / fs);
        ep.actions.at(t, 0) = static_cast<float>(0.4 * std::sin(6.2832f * f * s + ph) / fs);
        ep.actions.at(t, 1) = static_cast<float>(0.2 * std::cos(6.2832f * f * s) / fs);
        ep.actions.at(t, 2) = std::sin(3.1416f * s + ph) > 0 ? 1.0f : -1.0f;
      }
      ds.episodes.push_back(std::move(ep));
    }
  }
  return ds;
}

CatTrainOptions tiny(const testing::ScratchDir& dir, const std::string& name,
                     const std::string& units) {
  CatTrainOptions o;
  o.out = dir.file(name);
  o.preset = "tiny";
  o.steps = 12;
  o.batch = 8;
  o.warmup = 2;
  o.val_every = 100;
  o.checkpoint_every = 100;
  o.threads = 2;
  o.quiet = true;
  o.delta_units = units;
  return o;
}

TEST(CatRateUnitsTest, PerSecondTokenizerFitsVelocitiesAndAppliesThemAtEachRate) {
  testing::ScratchDir dir;
  const data::Dataset ds = delta_dataset({10.0, 40.0}, 3);
  const CatTrainOptions o = tiny(dir, "second.ckpt", "second");
  train_cat(o, ds);
  ASSERT_TRUE(CheckpointReader::open(o.out).has("rate_units"));
  const CatTokenizer cat = CatTokenizer::load(o.out);
  EXPECT_EQ(cat.rate_units().per_second_dims(), (std::vector<bool>{true, true, false}));

  // The normalizer's range is that of the velocities pooled over both rates.
  std::vector<float> velocity;
  for (const auto& e : ds.episodes) {
    for (int64_t t = 0; t < e.num_frames(); ++t) {
      velocity.push_back(static_cast<float>(e.actions.at(t, 0) * e.fs));
    }
  }
  EXPECT_NEAR(cat.normalizer().high()[0], data::quantile(velocity, 0.99), 1e-6);
  EXPECT_NEAR(cat.normalizer().low()[0], data::quantile(velocity, 0.01), 1e-6);

  // encode/decode at 40 Hz: the model sees normalize(a · fs) and its output comes back ÷ fs.
  const data::Episode& fast = ds.episodes.back();
  const data::Chunk chunk = data::extract_chunk(fast, 0, 40);
  at::Tensor a =
      at::from_blob(const_cast<float*>(chunk.actions.values.data()), {1, 40, 3}, at::kFloat)
          .clone();
  const at::Tensor fs = at::full({1}, 40.0f);
  at::Tensor scaled = a.clone();
  scaled.select(2, 0).mul_(40.0f);
  scaled.select(2, 1).mul_(40.0f);
  EXPECT_TRUE(at::allclose(cat.to_model_units(a, fs), cat.normalize(scaled), 1e-5, 1e-6));
  EXPECT_TRUE(at::allclose(cat.from_model_units(cat.to_model_units(a, fs), fs), a, 1e-5, 1e-7));

  const at::Tensor z = cat.encode(chunk.actions, 40.0);
  at::Tensor expected =
      cat.denormalize(const_cast<CatTokenizer&>(cat).model()->decode(z.unsqueeze(0), fs, 40));
  expected.select(2, 0).div_(40.0f);
  expected.select(2, 1).div_(40.0f);
  const data::Array2f back = cat.decode(z, 40.0, 40);
  EXPECT_TRUE(
      at::allclose(at::from_blob(const_cast<float*>(back.values.data()), {1, 40, 3}, at::kFloat),
                   expected, 1e-5, 1e-7));

  // A codec file keeps the units.
  CatCodec codec(CatCodecOptions{}, CatTokenizer::load(o.out));
  CheckpointWriter writer;
  codec.save_state(writer);
  auto again = load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "again"));
  EXPECT_EQ(static_cast<CatCodec&>(*again).tokenizer().rate_units().per_second_dims(),
            cat.rate_units().per_second_dims());
  EXPECT_EQ(again->decode(again->encode(chunk.actions, 40.0), 40.0, 40).values, back.values);
  // Its recipe, read back from the plain checkpoint, says so.
  EXPECT_EQ(static_cast<CatCodec&>(*load_cat_codec(CheckpointReader::open(o.out)))
                .cat_options()
                .delta_units,
            "second");
}

TEST(CatRateUnitsTest, PerSecondIsTheDefaultAndRunsThatRecordNoUnitsWereStep) {
  testing::ScratchDir dir;
  EXPECT_EQ(CatTrainOptions{}.delta_units, "second");
  EXPECT_EQ(CatCodecOptions{}.delta_units, "second");
  const CatTrainOptions o = tiny(dir, "step.ckpt", "step");
  train_cat(o, delta_dataset({20.0}, 5));
  // A step run records no units (as every run before the option did): its recipe reads as step.
  auto plain = load_cat_codec(CheckpointReader::open(o.out));
  EXPECT_EQ(static_cast<CatCodec&>(*plain).cat_options().delta_units, "step");

  // A codec file records its units; one without the key (written before it existed) is step.
  CatCodecOptions options;
  CatCodec codec(options, CatTokenizer::load(o.out));
  CheckpointWriter writer;
  codec.save_state(writer);
  auto recorded = load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "new"));
  EXPECT_EQ(static_cast<CatCodec&>(*recorded).cat_options().delta_units, "second");
  nlohmann::json old = options.to_json();
  old.erase("delta_units");
  writer.put_json("cat.options", old);
  auto legacy = load_cat_codec(CheckpointReader::from_bytes(writer.serialize(), "old"));
  EXPECT_EQ(static_cast<CatCodec&>(*legacy).cat_options().delta_units, "step");
  options.delta_units = "minute";
  EXPECT_THROW(options.validate(), Error);

  // Resuming it under today's default names the units to pass.
  CatTrainOptions resume = o;
  resume.delta_units = "second";
  resume.steps = 20;
  resume.resume = true;
  const std::string e = testing::error_of([&] { train_cat(resume, delta_dataset({20.0}, 5)); });
  EXPECT_NE(e.find("was trained with --delta-units step, not second; pass --delta-units step"),
            std::string::npos)
      << e;
}

TEST(CatRateUnitsTest, StepUnitsWriteNoSectionAndBadUnitsAreErrors) {
  testing::ScratchDir dir;
  const CatTrainOptions o = tiny(dir, "step.ckpt", "step");
  train_cat(o, delta_dataset({20.0}, 5));
  EXPECT_FALSE(CheckpointReader::open(o.out).has("rate_units"));
  const LoadedCat step = load_cat_checkpoint(o.out);
  EXPECT_TRUE(step.rate_units.identity());

  CatTrainOptions bad = o;
  bad.delta_units = "minute";
  EXPECT_THROW(bad.validate(false), Error);

  // Per-second units need one set of kinds: an episode whose dimension 0 is absolute is named.
  data::Dataset mixed = delta_dataset({20.0}, 6);
  mixed.episodes[1].action_kinds[0] = K::kAbsolute;
  mixed.episodes[1].source = "mixed.hdf5";
  CatTrainOptions second = tiny(dir, "mixed.ckpt", "second");
  const std::string e = testing::error_of([&] { train_cat(second, mixed); });
  EXPECT_NE(e.find("mixed.hdf5 episode 1"), std::string::npos) << e;

  // Rate units for another action dimension than the config's: refused on load, file named.
  const std::string path = dir.file("mismatch.ckpt");
  CatModel model = step.model;
  save_cat_checkpoint(path, step.config, step.normalizer, model, nullptr, step.training, nullptr,
                      data::RateUnits::per_second({K::kDelta, K::kDelta}, 2));
  try {
    load_cat_checkpoint(path);
    ADD_FAILURE() << "loaded rate units of the wrong dimension";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mismatch.ckpt"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trajcat::codec
