// Data-parallel policy training (nn/distributed.h, ranks as threads over a FileStore): 2 ranks
// × batch 16 end with the parameters of 1 rank × batch 32, and a run resumes at another world
// size.

#include <gtest/gtest.h>

#include <algorithm>

#include <ATen/ATen.h>

#include "support/distributed_ranks.h"
#include "support/test_support.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/nn/distributed.h"
#include "trajcat/policy/policy_checkpoint.h"
#include "trajcat/policy/policy_trainer.h"
#include "trajcat/sim/collect.h"

namespace trajcat::policy {
namespace {

/// Four lift demonstrations at 10 Hz, written once per test binary.
const std::string& demos() {
  static testing::ScratchDir* dir = new testing::ScratchDir();
  static const std::string path = [] {
    sim::CollectOptions o;
    o.task = "lift";
    o.fs = 10;
    o.episodes = 4;
    o.quiet = true;
    const std::string p = dir->file("lift-10hz.hdf5");
    data::save_dataset(sim::collect_demonstrations(o).dataset, p);
    return p;
  }();
  return path;
}

/// Raw chunks (padded tails: masks differ between rows), smallest preset, the default learning
/// rate and warmup. (With lr 2e-3 and no warmup, AdamW amplifies float rounding so much that
/// merely changing the thread count of one process moves the parameters by 1e-4 in 20 steps:
/// no sharding could then be compared at 1e-5; docs/distributed.md.)
PolicyTrainOptions options(const testing::ScratchDir& dir, const std::string& name, int64_t batch) {
  PolicyTrainOptions o;
  o.data = {demos()};
  o.out = dir.file(name);
  o.representation = "raw";
  o.preset = "tiny";
  o.steps = 20;
  o.batch = batch;
  o.lr = 3e-4;
  o.warmup = 100;
  o.seed = 3;
  o.threads = 1;
  o.quiet = true;
  o.checkpoint_every = 10;
  return o;
}

void train(const PolicyTrainOptions& base, int world, const testing::ScratchDir& dir,
           const std::string& store) {
  if (world == 1) {
    train_policy(base);
    return;
  }
  testing::run_ranks(world, dir.file(store), 30.0, [&](int, std::shared_ptr<nn::Distributed> d) {
    PolicyTrainOptions o = base;
    o.distributed = d;
    train_policy(o);
  });
}

double max_parameter_difference(const std::string& a, const std::string& b) {
  LoadedPolicy x = load_policy_checkpoint(a), y = load_policy_checkpoint(b);
  auto py = y.model->named_parameters();
  double worst = 0;
  for (const auto& p : x.model->named_parameters()) {
    worst = std::max(worst, (p.value() - py[p.key()]).abs().max().item<double>());
  }
  return worst;
}

TEST(PolicyDistributedTest, TwoRanksOfSixteenEqualOneRankOfThirtyTwo) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  train(options(dir, "one.ckpt", 32), 1, dir, "");
  train(options(dir, "two.ckpt", 32), 2, dir, "store");
  EXPECT_LE(max_parameter_difference(dir.file("one.ckpt"), dir.file("two.ckpt")), 1e-5);
  // The comparison can fail: half the batch moves the parameters far more than 1e-5.
  train(options(dir, "half.ckpt", 16), 1, dir, "");
  EXPECT_GT(max_parameter_difference(dir.file("one.ckpt"), dir.file("half.ckpt")), 1e-4);
}

TEST(PolicyDistributedTest, ResumesAtAnotherWorldSize) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  train(options(dir, "straight.ckpt", 32), 2, dir, "store-a");
  PolicyTrainOptions first = options(dir, "resumed.ckpt", 32);
  first.stop_at = 10;
  train(first, 1, dir, "");  // 1 rank for 10 steps
  PolicyTrainOptions second = options(dir, "resumed.ckpt", 32);
  second.resume = true;
  train(second, 2, dir, "store-b");  // then 2 ranks to 20
  EXPECT_LE(max_parameter_difference(dir.file("straight.ckpt"), dir.file("resumed.ckpt")), 1e-5);
}

}  // namespace
}  // namespace trajcat::policy
