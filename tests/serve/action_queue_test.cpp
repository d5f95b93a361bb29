// The robot-side action queue against a fake policy whose action is its own time (and a
// chunk id), so every step can be checked: which chunk it came from, latency compensation,
// the three blends, holding the last action when the answer is late or the server fails.

#include "trajcat/serve/action_queue.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "support/test_support.h"

namespace trajcat::serve {
namespace {

/// Answers with action [t_since_observation, chunk id]; optionally slow or failing.
struct FakePolicy {
  std::atomic<int> calls{0};
  std::atomic<int> delay_ms{0};
  std::atomic<bool> failing{false};
  std::mutex mutex;
  std::vector<ActQuery> queries;

  ChunkRequest function() {
    return [this](const ActQuery& q) {
      const int id = calls++;
      {
        std::lock_guard<std::mutex> lock(mutex);
        queries.push_back(q);
      }
      if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms.load()));
      if (failing) throw Error("server down");
      TimedActions a;
      a.times_s = q.times_s;
      a.actions = data::Array2f(static_cast<int64_t>(q.times_s.size()), 2);
      for (size_t i = 0; i < q.times_s.size(); ++i) {
        a.actions.at(static_cast<int64_t>(i), 0) =
            static_cast<float>(q.times_s[i] - q.observation_time_s);
        a.actions.at(static_cast<int64_t>(i), 1) = static_cast<float>(id);
      }
      return a;
    };
  }
  ActQuery query(size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    return queries.at(i);
  }
};

ActionQueueOptions options(Blend blend = Blend::kReceding) {
  ActionQueueOptions o;
  o.fs = 10;
  o.window_s = 1.0;
  o.blend = blend;
  o.refill_fraction = 0.5;
  return o;
}

const policy::ObservationMap kObs = {{"x", {1.0f}}};

/// Steps until the request made at some step has been answered (the fake answers fast).
QueueStep step_waiting(ActionQueue& q, double t) {
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return q.next(kObs, t);
}

TEST(ActionQueue, FirstChunkCoversTheWindowAndRefillsAtTheThreshold) {
  FakePolicy p;
  ActionQueue q(p.function(), options());
  q.start(kObs, 0.0, 42);
  ASSERT_EQ(p.calls, 1);
  EXPECT_EQ(p.query(0).times_s.size(), 10u);  // N = 10 steps from t = 0
  ASSERT_TRUE(p.query(0).seed.has_value());
  EXPECT_EQ(*p.query(0).seed, 42u);
  for (int k = 0; k < 10; ++k) {
    const QueueStep s = step_waiting(q, k / 10.0);
    ASSERT_FALSE(s.held) << k;
    if (k <= 5) {
      EXPECT_EQ(s.action[1], 0) << k;  // the first chunk
      EXPECT_NEAR(s.action[0], k / 10.0, 1e-6) << k;
    }
    // Fewer than 5 left after step 5 (4 queued): the request leaves at step 5.
    EXPECT_EQ(s.requested, k == 5) << k;
  }
  ASSERT_GE(p.calls, 2);
  const ActQuery second = p.query(1);
  EXPECT_DOUBLE_EQ(second.observation_time_s, 0.5);
  EXPECT_NEAR(second.times_s.front(), 0.6, 1e-9);  // never the step it was asked at
  EXPECT_NEAR(second.times_s.back(), 1.4, 1e-9);
  EXPECT_EQ(*second.seed, 43u);  // seed + request index
}

TEST(ActionQueue, RecedingReplacesTheQueueFromTheNewChunk) {
  FakePolicy p;
  ActionQueue q(p.function(), options(Blend::kReceding));
  q.start(kObs, 0.0);
  for (int k = 0; k <= 5; ++k) step_waiting(q, k / 10.0);
  const QueueStep s6 = step_waiting(q, 0.6);
  EXPECT_EQ(s6.action[1], 1);  // the second chunk, observed at 0.5
  EXPECT_NEAR(s6.action[0], 0.1, 1e-6);
  EXPECT_GE(s6.latency_ms, 0);
}

TEST(ActionQueue, LinearBlendCrossFadesTheOverlap) {
  FakePolicy p;
  ActionQueue q(p.function(), options(Blend::kLinear));
  q.start(kObs, 0.0);
  for (int k = 0; k <= 5; ++k) step_waiting(q, k / 10.0);
  // Overlap of chunk 0 (t = 0.6..0.9) with chunk 1 (t = 0.6..1.4): 4 steps, weights 1/5..4/5.
  for (int k = 6; k <= 9; ++k) {
    const QueueStep s = step_waiting(q, k / 10.0);
    const float w = static_cast<float>(k - 5) / 5.0f;
    EXPECT_NEAR(s.action[1], w * 1.0f, 1e-5) << k;
    EXPECT_NEAR(s.action[0], (1 - w) * (k / 10.0f) + w * (k / 10.0f - 0.5f), 1e-5) << k;
  }
  EXPECT_EQ(step_waiting(q, 1.0).action[1], 1);  // past the overlap: the new chunk alone
}

TEST(ActionQueue, NoBlendRunsTheQueueOutFirst) {
  FakePolicy p;
  ActionQueue q(p.function(), options(Blend::kNone));
  q.start(kObs, 0.0);
  for (int k = 0; k <= 9; ++k) {
    EXPECT_EQ(step_waiting(q, k / 10.0).action[1], 0) << k;  // all of chunk 0
  }
  const QueueStep s = step_waiting(q, 1.0);
  EXPECT_EQ(s.action[1], 1);
  EXPECT_NEAR(s.action[0], 0.5, 1e-6);  // chunk 1 at t = 1.0, observed at 0.5
}

TEST(ActionQueue, LatencyMovesTheFirstRequestedTime) {
  FakePolicy p;
  p.delay_ms = 250;  // 2.5 steps at 10 Hz
  ActionQueueOptions o = options();
  o.refill_fraction = 0.9;
  ActionQueue q(p.function(), o);
  q.start(kObs, 0.0);
  EXPECT_GE(q.latency_estimate_s(), 0.25);
  q.next(kObs, 0.0);
  q.next(kObs, 0.1);  // 8 left < 9: asks now
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const ActQuery second = p.query(1);
  // 0.25 s of latency: the first action it asks for runs 3 steps later, at 0.1 + 0.3.
  EXPECT_NEAR(second.times_s.front(), 0.4, 1e-9);
}

TEST(ActionQueue, HoldsTheLastActionWhenTheServerFails) {
  FakePolicy p;
  ActionQueueOptions o = options();
  o.retry_s = 0;
  ActionQueue q(p.function(), o);
  q.start(kObs, 0.0);
  p.failing = true;
  QueueStep last;
  std::string error;
  for (int k = 0; k < 15; ++k) {
    last = step_waiting(q, k / 10.0);
    if (!last.error.empty()) error = last.error;
    if (k < 10) EXPECT_FALSE(last.held) << k;
  }
  EXPECT_TRUE(last.held);
  EXPECT_NEAR(last.action[0], 0.9, 1e-6);  // the last queued action, held
  EXPECT_NE(error.find("server down"), std::string::npos);
  p.failing = false;  // the server is back: the queue fills again
  QueueStep back;
  for (int k = 15; k < 20 && (back.held || k == 15); ++k) back = step_waiting(q, k / 10.0);
  EXPECT_FALSE(back.held);
}

TEST(ActionQueue, SlowAnswerIsHeldNotWaitedFor) {
  FakePolicy p;
  ActionQueueOptions o = options();
  o.refill_fraction = 0.1;  // asks with one action left
  ActionQueue q(p.function(), o);
  q.start(kObs, 0.0);
  p.delay_ms = 400;
  int held = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 12; ++k) held += q.next(kObs, k / 10.0).held ? 1 : 0;
  // next() never waited for the slow answer: 12 steps in far less than its 400 ms.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(300));
  EXPECT_EQ(held, 2);  // steps 10 and 11 had nothing queued
}

TEST(ActionQueue, OptionsAreChecked) {
  FakePolicy p;
  ActionQueueOptions o = options();
  o.refill_fraction = 0;
  EXPECT_NE(::trajcat::testing::error_of([&] { ActionQueue q(p.function(), o); }).find("--refill"),
            std::string::npos);
  o = options();
  o.fs = 1;  // 1 Hz × 1 s: one step
  EXPECT_THROW(ActionQueue(p.function(), o), Error);
  EXPECT_THROW(parse_blend("cubic"), Error);
  EXPECT_EQ(parse_blend("linear"), Blend::kLinear);
}

}  // namespace
}  // namespace trajcat::serve
