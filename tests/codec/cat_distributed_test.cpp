// Data-parallel tokenizer training (nn/distributed.h, ranks as threads over a FileStore):
// 2 ranks × batch 16 end with the parameters of 1 rank × batch 32, a rank that stops makes the
// other fail, and a run resumes at another world size.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>

#include <ATen/ATen.h>

#include "support/distributed_ranks.h"
#include "support/test_support.h"
#include "synthetic_actions.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/distributed.h"

namespace trajcat::codec {
namespace {

/// Two rates (two chunk lengths), short episodes (padded tails: masks differ between rows),
/// the dispersive term on, the augmentation on: every path that must be sharded exactly.
CatTrainOptions options(const testing::ScratchDir& dir, const std::string& name, int64_t batch) {
  CatTrainOptions o;
  o.out = dir.file(name);
  o.preset = "tiny";
  o.chunk = 0;
  o.window_s = 1.0;
  o.steps = 20;
  o.batch = batch;
  o.lr = 2e-3;
  o.warmup = 0;
  o.augment_shift = 0.05;
  o.seed = 7;
  o.threads = 1;
  o.checkpoint_every = 10;
  o.val_every = 1000;
  o.quiet = true;
  return o;
}

data::Dataset training_set() { return testdata::smooth_dataset({10, 20}, 4, 3, 1.6, 5); }

/// Trains with `world` ranks as threads (world 1: this thread alone, no process group).
CatTrainResult train(const CatTrainOptions& base, int world, const testing::ScratchDir& dir,
                     const std::string& store) {
  if (world == 1) return train_cat(base, training_set());
  CatTrainResult rank0;
  testing::run_ranks(world, dir.file(store), 30.0, [&](int r, std::shared_ptr<nn::Distributed> d) {
    CatTrainOptions o = base;
    o.distributed = d;
    CatTrainResult res = train_cat(o, training_set());
    if (r == 0) rank0 = res;
  });
  return rank0;
}

double max_parameter_difference(const std::string& a, const std::string& b) {
  LoadedCat x = load_cat_checkpoint(a), y = load_cat_checkpoint(b);
  auto py = y.model->named_parameters();
  double worst = 0;
  for (const auto& p : x.model->named_parameters()) {
    worst = std::max(worst, (p.value() - py[p.key()]).abs().max().item<double>());
  }
  return worst;
}

TEST(CatDistributedTest, TwoRanksOfSixteenEqualOneRankOfThirtyTwo) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  train(options(dir, "one.ckpt", 32), 1, dir, "");
  train(options(dir, "two.ckpt", 32), 2, dir, "store");
  EXPECT_LE(max_parameter_difference(dir.file("one.ckpt"), dir.file("two.ckpt")), 1e-5);
  // The comparison can fail: half the batch moves the parameters far more than 1e-5.
  train(options(dir, "half.ckpt", 16), 1, dir, "");
  EXPECT_GT(max_parameter_difference(dir.file("one.ckpt"), dir.file("half.ckpt")), 1e-3);
  // Rank 1 never writes: the checkpoint and metrics are rank 0's alone (the steps once each).
  LoadedCat two = load_cat_checkpoint(dir.file("two.ckpt"));
  EXPECT_EQ(two.training.at("step").get<int64_t>(), 20);
}

TEST(CatDistributedTest, ThreeRanksWithUnevenShardsEqualOneRank) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  train(options(dir, "one.ckpt", 10), 1, dir, "");
  train(options(dir, "three.ckpt", 10), 3, dir, "store");  // shards of 3, 3, 4 rows
  // Products of 3 or 4 rows round differently from products of 10, and 20 AdamW steps amplify
  // that in the smallest gradients: 5.5e-6 with every row of the last blocks computed, 1.2e-5
  // with nn::Transformer::forward_rows (its products have other shapes). Half the batch moves
  // the parameters by more than 1e-3 (the two-rank test above).
  EXPECT_LE(max_parameter_difference(dir.file("one.ckpt"), dir.file("three.ckpt")), 2e-5);
}

TEST(CatDistributedTest, ResumesAtAnotherWorldSize) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  train(options(dir, "straight.ckpt", 32), 1, dir, "");
  CatTrainOptions first = options(dir, "resumed.ckpt", 32);
  first.stop_at = 10;
  train(first, 2, dir, "store");  // 2 ranks for 10 steps
  CatTrainOptions second = options(dir, "resumed.ckpt", 32);
  second.resume = true;
  train(second, 1, dir, "");  // then 1 rank to 20
  EXPECT_LE(max_parameter_difference(dir.file("straight.ckpt"), dir.file("resumed.ckpt")), 1e-5);
}

TEST(CatDistributedTest, ARankThatStopsMakesTheOtherFailWithinTheTimeout) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  std::string message;
  double wait_s = 0;
  try {
    testing::run_ranks(2, dir.file("store"), 2.0, [&](int r, std::shared_ptr<nn::Distributed> d) {
      CatTrainOptions o = options(dir, "dead.ckpt", 32);
      o.steps = 1000;
      o.distributed = d;
      if (r == 1) o.stop_at = 10;  // rank 1 leaves after its checkpoint step, as if it died
      const auto t0 = std::chrono::steady_clock::now();
      try {
        train_cat(o, training_set());
      } catch (const Error& e) {
        wait_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        throw;
      }
    });
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("rank 0 of 2"), std::string::npos) << message;
  EXPECT_NE(message.find("failed"), std::string::npos) << message;
  EXPECT_GT(wait_s, 0.0);
  EXPECT_LT(wait_s, 30.0);
}

}  // namespace
}  // namespace trajcat::codec
