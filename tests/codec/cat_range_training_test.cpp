// Continuous-rate training (--fs-range), fine-tuning from a checkpoint (--init), and the
// unclipped normalization: an out-of-range chunk reconstructs as well as an in-range one.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include <ATen/ATen.h>

#include "support/test_support.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/codec/recon_eval.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"

namespace trajcat::codec {
namespace {

/// Smooth D-dim trajectories (sinusoids of `f_low` to `f_low` + 0.5 Hz) at fs.
data::Dataset synthetic(int episodes, int64_t dim, double fs, uint32_t seed, float f_low = 0.2f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  data::Dataset ds;
  for (int e = 0; e < episodes; ++e) {
    data::Episode ep;
    ep.fs = fs;
    ep.index = e;
    ep.actions = data::Array2f(static_cast<int64_t>(3 * fs) + 5 * e, dim);
    for (int64_t d = 0; d < dim; ++d) {
      const float f = f_low + 0.5f * u(rng), ph = 6.28f * u(rng), amp = 0.5f + u(rng);
      for (int64_t t = 0; t < ep.actions.rows; ++t) {
        ep.actions.at(t, d) = amp * std::sin(6.2832f * f * static_cast<float>(t / fs) + ph);
      }
    }
    ds.episodes.push_back(std::move(ep));
  }
  return ds;
}

CatTrainOptions tiny(const testing::ScratchDir& dir, const std::string& name) {
  CatTrainOptions o;
  o.out = dir.file(name);
  o.preset = "tiny";
  o.steps = 16;
  o.batch = 8;
  o.lr = 3e-3;
  o.warmup = 4;
  o.val_every = 8;
  o.checkpoint_every = 8;
  o.threads = 2;
  o.quiet = true;
  return o;
}

TEST(CatRangeTrainingTest, TrainsOnContinuousRatesAndResumesExactly) {
  testing::ScratchDir dir;
  const std::string data = dir.file("synthetic.hdf5");
  data::save_dataset(synthetic(6, 3, 30.0, 3), data);
  CatTrainOptions o = tiny(dir, "range.ckpt");
  o.data = {data};
  o.episodes = "0-3";
  o.val_episodes = "4-5";
  o.fs_range_low = 8.0;
  o.fs_range_high = 40.0;
  CatTrainResult r = train_cat(o);
  ASSERT_TRUE(r.last_validation.is_array());
  ASSERT_EQ(r.last_validation.size(), 3u);  // the range's ends and geometric middle
  EXPECT_DOUBLE_EQ(r.last_validation[1]["fs"].get<double>(), std::sqrt(8.0 * 40.0));
  LoadedCat straight = load_cat_checkpoint(o.out);
  EXPECT_EQ(straight.training["fs_range"], (std::vector<double>{8.0, 40.0}));
  EXPECT_FALSE(straight.normalizer.options().clip);

  CatTrainOptions part = tiny(dir, "resumed.ckpt");
  part.data = o.data;
  part.episodes = o.episodes;
  part.val_episodes = o.val_episodes;
  part.fs_range_low = 8.0;
  part.fs_range_high = 40.0;
  part.stop_at = 8;
  train_cat(part);
  part.stop_at = 0;
  part.resume = true;
  train_cat(part);
  LoadedCat resumed = load_cat_checkpoint(part.out);
  auto pa = straight.model->named_parameters();
  auto pb = resumed.model->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(at::equal(p.value(), pb[p.key()])) << p.key();

  CatTrainOptions bad = o;
  bad.fs_mix = {10, 20};
  EXPECT_THROW(bad.validate(), Error);  // --fs-range and --fs-mix exclude each other
  bad.fs_mix = {};
  bad.fs_range_high = 4.0;
  EXPECT_THROW(bad.validate(), Error);
}

TEST(CatRangeTrainingTest, BalancedFilesAreRecordedAndKeptOnResume) {
  testing::ScratchDir dir;
  const std::string small = dir.file("small.hdf5"), large = dir.file("large.hdf5");
  data::save_dataset(synthetic(1, 3, 30.0, 4), small);
  data::save_dataset(synthetic(6, 3, 30.0, 5), large);
  CatTrainOptions o = tiny(dir, "balanced.ckpt");
  o.data = {small, large};
  o.fs_range_low = 8.0;
  o.fs_range_high = 40.0;
  o.balance = "files";
  o.stop_at = 8;
  train_cat(o);
  EXPECT_EQ(load_cat_checkpoint(o.out).training["options"].value("balance", ""), "files");

  CatTrainOptions other = o;  // the same run without balancing is another run
  other.stop_at = 0;
  other.resume = true;
  other.balance = "none";
  EXPECT_THROW(train_cat(other), Error);
  other.balance = "files";
  EXPECT_EQ(train_cat(other).step, 16);

  CatTrainOptions unbalanced = tiny(dir, "plain.ckpt");  // the default records no key
  unbalanced.data = o.data;
  unbalanced.steps = 2;
  train_cat(unbalanced);
  EXPECT_FALSE(load_cat_checkpoint(unbalanced.out).training["options"].contains("balance"));

  CatTrainOptions bad = o;
  bad.balance = "tasks";
  EXPECT_THROW(bad.validate(), Error);
  EXPECT_THROW(train_cat(o, synthetic(2, 3, 30.0, 6), {}), Error);  // in memory: no files
}

TEST(CatRangeTrainingTest, InitFineTunesFromACheckpoint) {
  testing::ScratchDir dir;
  CatTrainOptions base = tiny(dir, "base.ckpt");
  base.delta_units = "step";
  train_cat(base, synthetic(4, 3, 20.0, 1));
  LoadedCat pre = load_cat_checkpoint(base.out);

  // One step at a negligible rate: the fine-tuned model starts from the checkpoint's weights,
  // config and normalizer (not a fresh initialization).
  CatTrainOptions tune = tiny(dir, "tuned.ckpt");
  tune.init = base.out;
  tune.steps = 1;
  tune.warmup = 0;
  tune.lr = 1e-12;
  tune.lr_min = 0;
  train_cat(tune, synthetic(3, 3, 25.0, 9));
  LoadedCat tuned = load_cat_checkpoint(tune.out);
  EXPECT_EQ(tuned.config.to_json(), pre.config.to_json());
  EXPECT_EQ(tuned.normalizer.to_json(), pre.normalizer.to_json());
  EXPECT_EQ(tuned.training["init"], base.out);
  // The run keeps (and records) the initial tokenizer's units, not the default --delta-units.
  EXPECT_EQ(tune.delta_units, "second");
  EXPECT_EQ(tuned.training["options"].value("delta_units", std::string("step")), "step");
  auto pa = pre.model->named_parameters();
  auto pb = tuned.model->named_parameters();
  for (const auto& p : pa) {
    EXPECT_TRUE(at::allclose(p.value(), pb[p.key()], 0, 1e-6)) << p.key();
  }
  // Another action dimension, or architecture overrides, are refused.
  EXPECT_THROW(train_cat(tune, synthetic(3, 4, 25.0, 9)), Error);
  tune.config_overrides = {{"num_latents", 2}};
  EXPECT_THROW(train_cat(tune, synthetic(3, 3, 25.0, 9)), Error);
}

TEST(CatRangeTrainingTest, OutOfRangeChunkReconstructsWithinTheInRangeError) {
  testing::ScratchDir dir;
  CatTrainOptions o = tiny(dir, "shift.ckpt");
  o.steps = 300;
  o.batch = 16;
  o.warmup = 20;
  o.augment_shift = 1.0;
  o.val_every = 1000;
  o.checkpoint_every = 1000;
  o.config_overrides = {{"latent_norm", "none"}};
  // Slow curves (0.05–0.55 Hz) the tiny model learns in a few hundred steps.
  const data::Dataset train = synthetic(48, 3, 20.0, 5, 0.05f);
  train_cat(o, train);
  LoadedCat cat = load_cat_checkpoint(o.out);

  data::Dataset in_range = synthetic(3, 3, 20.0, 77, 0.05f);
  // Shifted by 0.6 in normalized units (0.3 of the q01–q99 range, which spans 2): the top of
  // every chunk lies beyond the training range.
  data::Dataset shifted = in_range;
  for (auto& e : shifted.episodes) {
    for (int64_t t = 0; t < e.actions.rows; ++t) {
      for (int64_t d = 0; d < 3; ++d) {
        const double range = cat.normalizer.high()[d] - cat.normalizer.low()[d];
        e.actions.at(t, d) += static_cast<float>(0.3 * range);
      }
    }
  }
  data::ChunkSpec spec;
  const ReconMetrics in = evaluate_reconstruction(cat.model, cat.normalizer, in_range, spec, 5);
  const ReconMetrics out = evaluate_reconstruction(cat.model, cat.normalizer, shifted, spec, 5);
  const ReconMetrics clipped =
      evaluate_reconstruction(cat.model, cat.normalizer.with_clip(true), shifted, spec, 5);
  std::printf(
      "in-range nmse %.4g, out-of-range nmse %.4g (clipped targets %.4g), clipping "
      "normalizer %.4g\n",
      in.nmse, out.nmse, out.nmse_clipped, clipped.nmse);
  // The shifted chunks lie outside [−1, 1] ...
  EXPECT_GT(out.nmse_clipped, 0.02);
  // ... and still come back about as well as the in-range ones,
  EXPECT_LT(out.nmse, 1.5 * in.nmse + 0.01);
  // while the same model behind a clipping normalizer loses part of the shift (measured: 0.100
  // vs 0.080; the tiny model's own error dominates both).
  EXPECT_GT(clipped.nmse, 1.1 * out.nmse);
}

}  // namespace
}  // namespace trajcat::codec
