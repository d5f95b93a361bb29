// The autoregressive head of fast / vq policies: a causal token head on the flow backbone,
// teacher-forced training whose loss falls, generation that ends with the stop token, the
// checkpoint round trip, the refusals, and an undecodable prediction held and counted.

#include <gtest/gtest.h>

#include <fstream>

#include <ATen/ATen.h>
#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/eval/closed_loop.h"
#include "trajcat/policy/policy.h"
#include "trajcat/policy/policy_model.h"
#include "trajcat/policy/policy_trainer.h"
#include "trajcat/sim/collect.h"
#include "trajcat/sim/env.h"

namespace trajcat::policy {
namespace {

/// Eight lift demonstrations at 10 Hz and a FAST and a VQ codec fitted on them, made once.
struct Fixture {
  testing::ScratchDir dir;
  std::string demos, fast, vq;
  Fixture() {
    sim::CollectOptions o;
    o.task = "lift";
    o.fs = 10;
    o.episodes = 8;
    o.quiet = true;
    demos = dir.file("lift-10hz.hdf5");
    data::save_dataset(sim::collect_demonstrations(o).dataset, demos);
    data::LoadOptions lo;
    lo.load_observations = false;
    data::ChunkSampler windows(data::load_dataset(demos, lo), {}, 0);
    auto f = codec::make_codec("fast", {{"scale", 10}, {"vocab_size", 256}});
    f->fit(windows, {});
    fast = dir.file("fast.codec");
    f->save(fast);
    auto v = codec::make_codec(
        "vq",
        {{"tokens", 2}, {"quantizers", 2}, {"codebook_size", 16}, {"d_model", 32}, {"layers", 1}});
    codec::FitOptions fo;
    fo.steps = 30;
    fo.batch = 16;
    fo.threads = 1;
    fo.quiet = true;
    v->fit(windows, fo);
    vq = dir.file("vq.codec");
    v->save(vq);
  }
};

const Fixture& fixture() {
  static const Fixture* f = new Fixture();
  return *f;
}

PolicyTrainOptions tiny(const testing::ScratchDir& dir, const std::string& repr) {
  PolicyTrainOptions o;
  o.data = {fixture().demos};
  o.out = dir.file(repr + "-policy.ckpt");
  o.representation = repr;
  o.codec = repr == "fast" ? fixture().fast : fixture().vq;
  o.preset = "tiny";
  o.steps = 120;
  o.batch = 16;
  o.lr = 3e-3;
  o.warmup = 5;
  o.threads = 1;
  o.quiet = true;
  o.checkpoint_every = 60;
  return o;
}

std::vector<double> losses(const std::string& metrics) {
  return testing::jsonl_numbers(metrics, "loss");
}

double mean(const std::vector<double>& v, size_t from, size_t to) {
  return testing::mean_of(v, from, to);
}

TEST(TokenPolicy, HeadIsCausalOverTheStream) {
  PolicyConfig c = PolicyConfig::preset("tiny");
  c.representation = "fast";
  c.obs = {{"a", 3}, {"b", 2}};
  c.tasks = {"default"};
  c.action_dim = 2;
  c.target_tokens = 6;
  c.target_dim = 1;
  c.vocab_size = 10;
  c.rates = {10};
  PolicyNet net(c);
  net->eval();
  const at::Tensor obs = at::randn({2, 5});
  const at::Tensor task = at::zeros({2}, at::kLong);
  const at::Tensor fs = at::full({2}, 10.0);
  at::Tensor tokens =
      at::tensor({11, 3, 4, 5, 6, 7, 11, 9, 9, 1, 2, 10}, at::kLong).reshape({2, 6});
  const at::Tensor logits = net->token_logits(obs, task, fs, tokens);
  EXPECT_EQ(logits.sizes().vec(), (std::vector<int64_t>{2, 6, 11}));
  // Changing token 4 leaves the logits of positions 0–3 unchanged, and changes position 4's.
  at::Tensor changed = tokens.clone();
  changed[0][4] = 0;
  const at::Tensor again = net->token_logits(obs, task, fs, changed);
  EXPECT_TRUE(at::allclose(logits.narrow(1, 0, 4), again.narrow(1, 0, 4), 1e-5, 1e-6));
  EXPECT_FALSE(at::allclose(logits[0][4], again[0][4]));
  // The observation reaches every position.
  const at::Tensor other = net->token_logits(obs + 1, task, fs, tokens);
  EXPECT_FALSE(at::allclose(logits[0][0], other[0][0]));
  // Too long a stream, an id beyond start, a flow call: errors.
  EXPECT_THROW(net->token_logits(obs, task, fs, at::zeros({2, 7}, at::kLong)), Error);
  EXPECT_THROW(net->token_logits(obs, task, fs, at::full({2, 2}, 12, at::kLong)), Error);
  EXPECT_THROW(net->condition(obs, task, fs, 6), Error);
}

/// The chunk act() returns, or an empty array when the prediction did not decode.
data::Array2f act_or_empty(Policy& policy, const sim::Observation& obs, double fs) {
  try {
    return policy.act(obs, fs);
  } catch (const UndecodableTokens&) {
    return {};
  }
}

TEST(TokenPolicy, FastTrainsActsAndRoundTrips) {
  testing::ScratchDir dir;
  const PolicyTrainOptions o = tiny(dir, "fast");
  const PolicyTrainResult r = train_policy(o);
  const auto l = losses(r.metrics_path);
  ASSERT_EQ(l.size(), 120u);
  // Cross-entropy over a BPE vocabulary falls slowly at this budget, but it falls.
  EXPECT_LT(mean(l, 100, 120), 0.85 * mean(l, 0, 10)) << mean(l, 0, 10);

  const LoadedPolicy loaded = load_policy_checkpoint(o.out);
  const PolicyConfig& c = loaded.config;
  EXPECT_EQ(c.representation, "fast");
  EXPECT_EQ(c.target_dim, 1);
  const auto codec = codec::load_codec(fixture().fast);
  EXPECT_EQ(c.vocab_size, codec->vocabulary());
  // A real chunk's stream, then stop tokens, decodes to exactly what the codec decodes.
  data::LoadOptions lo;
  lo.load_observations = false;
  data::ChunkSampler windows(data::load_dataset(fixture().demos, lo), {}, 0);
  const data::Chunk chunk = windows.chunk_at(3);
  const Targets t = loaded.representation->encode(data::make_batch({chunk}));
  EXPECT_EQ(t.values.sizes().vec(), (std::vector<int64_t>{1, c.target_tokens, 1}));
  const data::Array2f back = loaded.representation->decode(t.values[0], 10.0, 10);
  EXPECT_EQ(back.values, codec->decode(codec->encode(chunk.actions, 10.0), 10.0, 10).values);
  // Without a stop token, or cut inside the stream: undecodable.
  EXPECT_THROW(loaded.representation->decode(at::zeros({c.target_tokens, 1}), 10.0, 10),
               UndecodableTokens);

  // Greedy decoding is deterministic whatever the seed; a reloaded file predicts the same, and
  // what it predicts is a [10, 7] chunk or an UndecodableTokens.
  Policy policy = Policy::load(o.out, 3);
  Policy again = Policy::load(o.out, 99);
  sim::Env env("lift", {});
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const data::Array2f a = act_or_empty(policy, env.reset(seed), 10.0);
    const data::Array2f b = act_or_empty(again, env.reset(seed), 10.0);
    EXPECT_EQ(a.values, b.values);
    if (a.rows > 0) {
      EXPECT_EQ(a.cols, 7);
    }
  }
}

TEST(TokenPolicy, VqTrainsAndActsAtAnyRate) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "vq");
  const auto l = losses(train_policy(o).metrics_path);
  EXPECT_LT(mean(l, 100, 120), 0.8 * mean(l, 0, 10));
  Policy policy = Policy::load(o.out, 0);
  EXPECT_EQ(policy.config().target_tokens, 5);  // 2 levels × 2 tokens + stop
  EXPECT_EQ(policy.config().vocab_size, 16);
  sim::Env env("lift", {});
  int decoded = 0;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    try {
      EXPECT_EQ(policy.act(env.reset(seed), 25.0).rows, 25);
      ++decoded;
    } catch (const UndecodableTokens&) {
    }
  }
  EXPECT_GT(decoded, 0);
}

TEST(TokenPolicy, UndecodablePredictionsAreHeldAndCounted) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "fast");
  o.steps = 2;  // untrained: sampled at a high temperature, streams are random
  o.temperature = 50;
  train_policy(o);
  Policy policy = Policy::load(o.out, 0);
  EXPECT_EQ(policy.config().temperature, 50);
  RecedingHorizon runner(policy, 10.0);
  sim::Env env("lift", {});
  sim::Observation obs = env.reset(0);
  int64_t holds = 0;
  for (int step = 0; step < 40; ++step) {
    const int64_t before = runner.undecodable();
    const std::vector<float> a = runner.next(obs);
    ASSERT_EQ(a.size(), 7u);
    if (runner.undecodable() > before) {
      ++holds;
      // lift's actions: 6 delta dims, then the gripper (absolute): deltas held at 0.
      for (int d = 0; d < 6; ++d) EXPECT_EQ(a[static_cast<size_t>(d)], 0.0f);
    }
    sim::Action action;
    std::copy(a.begin(), a.end(), action.begin());
    obs = env.step(action).obs;
  }
  EXPECT_GT(runner.undecodable(), 0);
  EXPECT_GT(holds, 0);
  // The closed loop counts them per episode, and the episode runs to its end.
  eval::ClosedLoopOptions eo;
  eo.task = "lift";
  eo.fs = 10;
  eo.episodes = 1;
  eo.time_limit_s = 2;
  eo.quiet = true;
  const eval::ClosedLoopReport report = eval::evaluate_policy(policy, eo);
  EXPECT_GT(report.outcomes[0].undecodable, 0);
  EXPECT_GT(report.to_json()["undecodable_predictions"].get<int64_t>(), 0);
}

TEST(TokenPolicy, ConstrainedDecodingNeverFailsToDecode) {
  testing::ScratchDir dir;
  for (const char* repr : {"fast", "vq"}) {
    PolicyTrainOptions o = tiny(dir, repr);
    o.steps = 2;  // untrained: unconstrained greedy streams are rarely well formed
    o.constrained_decoding = true;
    train_policy(o);
    Policy policy = Policy::load(o.out, 0);
    EXPECT_TRUE(policy.config().constrained_decoding);
    sim::Env env("lift", {});
    // FAST streams grow with the rate: a policy trained at 10 Hz has positions for 10 Hz
    // chunks only; VQ codes have one size at every rate.
    const std::vector<double> rates =
        std::string(repr) == "fast" ? std::vector<double>{10.0} : std::vector<double>{10.0, 25.0};
    for (uint64_t seed = 0; seed < 4; ++seed) {
      for (double fs : rates) {
        data::Array2f chunk;
        EXPECT_NO_THROW(chunk = policy.act(env.reset(seed), fs)) << repr << " " << fs;
        EXPECT_EQ(chunk.rows, static_cast<int64_t>(fs)) << repr;
      }
    }
  }
}

TEST(TokenPolicy, Refusals) {
  testing::ScratchDir dir;
  PolicyTrainOptions o = tiny(dir, "fast");
  o.codec = fixture().vq;  // a vq file for --repr fast
  EXPECT_NE(testing::error_of([&] { train_policy(o); }).find("is a vq codec, not fast"),
            std::string::npos);
  o.codec.clear();
  EXPECT_NE(testing::error_of([&] { train_policy(o); }).find("--repr fast needs --codec"),
            std::string::npos);
  data::LoadOptions lo;
  lo.load_observations = false;
  data::ChunkSampler windows(data::load_dataset(fixture().demos, lo), {}, 0);
  auto dct = codec::make_codec("dct", {{"coefficients", 4}});
  dct->fit(windows, {});
  dct->save(dir.file("dct.codec"));
  o.codec = dir.file("dct.codec");
  EXPECT_NE(testing::error_of([&] { train_policy(o); }).find("continuous codec"),
            std::string::npos);
  o.codec = fixture().fast;
  o.temperature = -1;
  EXPECT_NE(testing::error_of([&] { train_policy(o); }).find("--temperature"), std::string::npos);
}

}  // namespace
}  // namespace trajcat::policy
