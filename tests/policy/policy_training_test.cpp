// Training a tiny flow-matching policy on simulated lift demonstrations: the loss falls, resume
// is exact, checkpoints are verified, and the runtime returns chunks of the right shape.

#include "trajcat/policy/policy_trainer.h"

#include <gtest/gtest.h>

#include <fstream>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/policy/policy.h"
#include "trajcat/sim/collect.h"
#include "trajcat/sim/env.h"

namespace trajcat::policy {
namespace {

/// Six lift demonstrations at 10 Hz, written once per test binary.
const std::string& demos() {
  static testing::ScratchDir* dir = new testing::ScratchDir();
  static const std::string path = [] {
    sim::CollectOptions o;
    o.task = "lift";
    o.fs = 10;
    o.episodes = 6;
    o.quiet = true;
    const std::string p = dir->file("lift-10hz.hdf5");
    data::save_dataset(sim::collect_demonstrations(o).dataset, p);
    return p;
  }();
  return path;
}

PolicyTrainOptions tiny(const testing::ScratchDir& dir, const std::string& name) {
  PolicyTrainOptions o;
  o.data = {demos()};
  o.out = dir.file(name);
  o.preset = "tiny";
  o.steps = 30;
  o.batch = 16;
  o.lr = 2e-3;
  o.warmup = 5;
  o.threads = 1;
  o.quiet = true;
  o.checkpoint_every = 10;
  return o;
}

std::vector<double> losses(const std::string& metrics) {
  return testing::jsonl_numbers(metrics, "loss");
}

double mean(const std::vector<double>& v, size_t from, size_t to) {
  return testing::mean_of(v, from, to);
}

TEST(PolicyTraining, RawLossFalls) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "raw.ckpt");
  o.steps = 150;
  PolicyTrainResult r = train_policy(o);
  EXPECT_EQ(r.step, 150);
  const auto l = losses(r.metrics_path);
  ASSERT_EQ(l.size(), 150u);
  EXPECT_LT(mean(l, 130, 150), 0.6 * mean(l, 0, 20));
}

TEST(PolicyTraining, CatRepresentationTrainsAndActs) {
  testing::ScratchDir dir;
  codec::CatTrainOptions co;
  co.data = {demos()};
  co.out = dir.file("cat.ckpt");
  co.preset = "tiny";
  co.steps = 20;
  co.batch = 8;
  co.threads = 1;
  co.quiet = true;
  codec::train_cat(co);
  PolicyTrainOptions o = tiny(dir, "cat-policy.ckpt");
  o.representation = "cat";
  o.tokenizer = co.out;
  o.steps = 100;
  PolicyTrainResult r = train_policy(o);
  const auto l = losses(r.metrics_path);
  EXPECT_LT(mean(l, 80, 100), 0.8 * mean(l, 0, 20));

  Policy policy = Policy::load(o.out, 3);
  EXPECT_EQ(policy.config().representation, "cat");
  EXPECT_EQ(policy.config().target_tokens, 4);
  sim::Env env("lift", {});
  const auto obs = env.reset(1);
  for (double fs : {10.0, 25.0}) {
    data::Array2f chunk = policy.act(obs, fs);
    EXPECT_EQ(chunk.rows, static_cast<int64_t>(fs));
    EXPECT_EQ(chunk.cols, 7);
    for (float v : chunk.values) EXPECT_TRUE(std::isfinite(v));
  }
  // act_at decodes the same sample at any times; on the step grid it is act().
  policy.reseed(9);
  const data::Array2f grid = policy.act(obs, 10.0);
  policy.reseed(9);
  const data::Array2f at_steps = policy.act_at(obs, 10.0, {0.0, 0.3, 0.9});
  for (int64_t d = 0; d < 7; ++d) {
    EXPECT_NEAR(at_steps.at(0, d), grid.at(0, d), 1e-4);
    EXPECT_NEAR(at_steps.at(1, d), grid.at(3, d), 1e-4);
    EXPECT_NEAR(at_steps.at(2, d), grid.at(9, d), 1e-4);
  }
  EXPECT_THROW(policy.act_at(obs, 10.0, {1.5}), Error);  // past the 1 s window
  // A cat policy predicts K tokens at every rate: queries at different rates batch together.
  at::Generator g10 = at::detail::createCPUGenerator(5), g25 = at::detail::createCPUGenerator(6);
  const auto batched = policy.act_at_batch(
      {{&obs, "", 10.0, {0.1, 0.5}, &g10}, {&obs, "", 25.0, {0.04, 0.96}, &g25}});
  g10 = at::detail::createCPUGenerator(5);
  g25 = at::detail::createCPUGenerator(6);
  const data::Array2f one10 = policy.act_at(obs, 10.0, {0.1, 0.5}, "", &g10);
  const data::Array2f one25 = policy.act_at(obs, 25.0, {0.04, 0.96}, "", &g25);
  for (size_t k = 0; k < one10.values.size(); ++k) {
    EXPECT_NEAR(batched[0].values[k], one10.values[k], 1e-4);
    EXPECT_NEAR(batched[1].values[k], one25.values[k], 1e-4);
  }
}

TEST(PolicyTraining, ContinuousCodecRepresentation) {
  testing::ScratchDir dir;
  data::LoadOptions lo;
  lo.load_observations = false;
  data::ChunkSampler windows(data::load_dataset(demos(), lo), {}, 0);
  auto dct = codec::make_codec("dct", {{"coefficients", 4}});
  dct->fit(windows, {});
  dct->save(dir.file("dct.codec"));
  PolicyTrainOptions o = tiny(dir, "dct-policy.ckpt");
  o.representation = "codec";
  o.codec = dir.file("dct.codec");
  o.steps = 40;
  train_policy(o);
  Policy policy = Policy::load(o.out, 1);
  EXPECT_EQ(policy.config().representation, "codec");
  EXPECT_EQ(policy.config().target_tokens, 4);
  EXPECT_EQ(policy.config().target_dim, 7);
  sim::Env env("lift", {});
  data::Array2f chunk = policy.act(env.reset(2), 10.0);
  EXPECT_EQ(chunk.rows, 10);
  EXPECT_EQ(chunk.cols, 7);
  // Between steps a codec policy interpolates its window linearly.
  policy.reseed(4);
  const data::Array2f grid = policy.act(env.reset(2), 10.0);
  policy.reseed(4);
  const data::Array2f mid = policy.act_at(env.reset(2), 10.0, {0.25, 0.95});
  for (int64_t d = 0; d < 7; ++d) {
    EXPECT_NEAR(mid.at(0, d), 0.5f * (grid.at(2, d) + grid.at(3, d)), 1e-5);
    EXPECT_NEAR(mid.at(1, d), grid.at(9, d), 1e-5);  // past the last step: held
  }

  // Discrete codes need an autoregressive head: refused with a clear error.
  auto fast = codec::make_codec("fast", {});
  fast->fit(windows, {});
  fast->save(dir.file("fast.codec"));
  o.codec = dir.file("fast.codec");
  o.out = dir.file("fast-policy.ckpt");
  EXPECT_THROW(train_policy(o), Error);
}

TEST(PolicyTraining, ResumeIsExact) {
  testing::ScratchDir dir;
  PolicyTrainOptions straight = tiny(dir, "straight.ckpt");
  train_policy(straight);
  PolicyTrainOptions split = tiny(dir, "split.ckpt");
  split.stop_at = 10;
  EXPECT_EQ(train_policy(split).step, 10);
  split.stop_at = 0;
  split.resume = true;
  EXPECT_EQ(train_policy(split).step, 30);
  LoadedPolicy a = load_policy_checkpoint(straight.out);
  LoadedPolicy b = load_policy_checkpoint(split.out);
  auto pb = b.model->named_parameters();
  for (const auto& p : a.model->named_parameters()) {
    EXPECT_TRUE(at::equal(p.value(), pb[p.key()])) << p.key();
  }
  // Other settings are refused on resume.
  PolicyTrainOptions other = split;
  other.lr = 1e-3;
  EXPECT_THROW(train_policy(other), Error);
}

TEST(PolicyTraining, CheckpointIsVerifiedAndRuntimeChecksInput) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "p.ckpt");
  o.steps = 5;
  train_policy(o);
  Policy policy = Policy::load(o.out, 0);
  sim::Env env("lift", {});
  auto obs = env.reset(0);
  // Receding horizon at 10 Hz: N = 10, 5 actions per prediction.
  RecedingHorizon runner(policy, 10.0);
  EXPECT_EQ(runner.execute_steps(), 5);
  for (int i = 0; i < 11; ++i) EXPECT_EQ(runner.next(obs).size(), 7u);
  EXPECT_EQ(runner.predictions(), 3);
  // Same seed, same chunk.
  Policy p1 = Policy::load(o.out, 5), p2 = Policy::load(o.out, 5);
  EXPECT_EQ(p1.act(obs, 10).values, p2.act(obs, 10).values);

  auto missing = obs;
  missing.erase("cube_pos");
  EXPECT_THROW(policy.act(missing, 10), Error);
  auto nan = obs;
  nan["eef_pos"][0] = std::nanf("");
  EXPECT_THROW(policy.act(nan, 10), Error);
  EXPECT_THROW(policy.act(obs, 0), Error);
  EXPECT_THROW(policy.act(obs, 10, "stack"), Error);

  std::string bytes = read_file(o.out);
  bytes[bytes.size() / 2] ^= 0x10;
  write_file_atomic(dir.file("bad.ckpt"), bytes);
  EXPECT_THROW(Policy::load(dir.file("bad.ckpt")), Error);
  EXPECT_THROW(Policy::load(dir.file("absent.ckpt")), Error);
}

TEST(PolicyTraining, BadOptionsAreRefused) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "p.ckpt");
  o.representation = "cat";  // no tokenizer
  EXPECT_THROW(train_policy(o), Error);
  o = tiny(dir, "p.ckpt");
  o.obs = {"no_such_stream"};
  EXPECT_THROW(train_policy(o), Error);
  o = tiny(dir, "p.ckpt");
  o.data = {dir.file("absent.hdf5")};
  EXPECT_THROW(train_policy(o), Error);
}

}  // namespace
}  // namespace trajcat::policy
