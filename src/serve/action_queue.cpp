#include "trajcat/serve/action_queue.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "trajcat/core/error.h"

namespace trajcat::serve {
namespace {

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr size_t kRoundTripsKept = 8;

}  // namespace

Blend parse_blend(const std::string& name) {
  if (name == "receding") return Blend::kReceding;
  if (name == "linear") return Blend::kLinear;
  if (name == "none") return Blend::kNone;
  fail("blend '{}': expected receding, linear or none", name);
}

const char* to_string(Blend blend) {
  switch (blend) {
    case Blend::kReceding:
      return "receding";
    case Blend::kLinear:
      return "linear";
    case Blend::kNone:
      return "none";
  }
  return "?";
}

void ActionQueueOptions::validate() const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "action queue: control rate {} Hz", fs);
  TRAJCAT_CHECK(std::isfinite(window_s) && window_s > 0, "action queue: window {} s", window_s);
  TRAJCAT_CHECK(std::llround(fs * window_s) >= 2,
                "action queue: {} Hz × {} s window is fewer than 2 steps", fs, window_s);
  TRAJCAT_CHECK(refill_fraction > 0 && refill_fraction <= 1,
                "--refill {}: expected a fraction of the chunk in (0, 1]", refill_fraction);
  TRAJCAT_CHECK(latency_margin_s >= 0 && latency_margin_s < window_s,
                "--latency-margin {} s: expected ≥ 0 and under the {} s window", latency_margin_s,
                window_s);
  TRAJCAT_CHECK(retry_s >= 0, "action queue: retry {} s", retry_s);
}

ActionQueue::ActionQueue(ChunkRequest request, ActionQueueOptions options)
    : request_(std::move(request)), o_(std::move(options)) {
  o_.validate();
  steps_ = std::llround(o_.fs * o_.window_s);
  worker_ = std::thread([this] { work(); });
}

ActionQueue::~ActionQueue() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

double ActionQueue::latency_estimate_s() const {
  double worst = 0;
  for (double r : round_trips_) worst = std::max(worst, r);
  return worst + o_.latency_margin_s;
}

void ActionQueue::note_round_trip(double seconds) {
  round_trips_.push_back(seconds);
  if (round_trips_.size() > kRoundTripsKept) round_trips_.pop_front();
}

void ActionQueue::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return stopping_ || pending_.has_value(); });
    if (stopping_) return;
    ActQuery q = std::move(*pending_);
    pending_.reset();
    lock.unlock();
    Finished done;
    const double t0 = steady_s();
    try {
      done.actions = request_(q);
    } catch (const std::exception& e) {
      done.error = e.what();
    }
    done.round_trip_s = steady_s() - t0;
    lock.lock();
    finished_ = std::move(done);
    in_flight_ = false;
    wake_.notify_all();
  }
}

ActQuery ActionQueue::query(const policy::ObservationMap& obs, double now, int64_t first_step) {
  ActQuery q;
  q.observation = obs;
  q.task = o_.task;
  q.observation_time_s = now;
  q.control_rate_hz = o_.fs;
  for (int64_t k = std::min(first_step, steps_ - 1); k < steps_; ++k) {
    q.times_s.push_back(now + static_cast<double>(k) / o_.fs);
  }
  if (seed_) q.seed = *seed_ + requests_;
  ++requests_;
  return q;
}

void ActionQueue::start(const policy::ObservationMap& obs, double now,
                        std::optional<uint64_t> seed) {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [&] { return !in_flight_; });  // a request of the last episode
    finished_.reset();
  }
  queue_.clear();
  last_.clear();
  retry_after_ = -1e300;
  seed_ = seed;
  requests_ = 0;
  const double t0 = steady_s();
  const TimedActions first = request_(query(obs, now, 0));
  note_round_trip(steady_s() - t0);
  merge(first);
}

void ActionQueue::merge(const TimedActions& chunk) {
  const double half_step = 0.5 / o_.fs;
  std::deque<Timed> incoming;
  for (int64_t i = 0; i < chunk.actions.rows; ++i) {
    const float* row = chunk.actions.row(i);
    incoming.push_back({chunk.times_s[static_cast<size_t>(i)], {row, row + chunk.actions.cols}});
  }
  if (incoming.empty()) return;
  if (o_.blend == Blend::kNone) {
    const double end = queue_.empty() ? -1e300 : queue_.back().t + half_step;
    for (Timed& e : incoming) {
      if (e.t > end) queue_.push_back(std::move(e));
    }
    return;
  }
  // Queued actions before the new chunk stay; from its first time on, the new chunk (receding)
  // or a cross-fade from the queued actions to it over the overlap (linear).
  const double start = incoming.front().t - half_step;
  std::deque<Timed> kept;
  std::deque<Timed> overlap;
  for (Timed& e : queue_) (e.t < start ? kept : overlap).push_back(std::move(e));
  if (o_.blend == Blend::kLinear) {
    const size_t n = std::min(overlap.size(), incoming.size());
    for (size_t i = 0; i < n; ++i) {
      const float w = static_cast<float>(i + 1) / static_cast<float>(n + 1);
      for (size_t d = 0; d < incoming[i].a.size() && d < overlap[i].a.size(); ++d) {
        incoming[i].a[d] = (1 - w) * overlap[i].a[d] + w * incoming[i].a[d];
      }
    }
  }
  for (Timed& e : incoming) kept.push_back(std::move(e));
  queue_ = std::move(kept);
}

void ActionQueue::absorb(QueueStep& step, double now) {
  std::optional<Finished> done;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done.swap(finished_);
  }
  if (!done) return;
  step.latency_ms = 1000 * done->round_trip_s;
  if (!done->error.empty()) {
    step.error = done->error;
    retry_after_ = now + o_.retry_s;
    return;
  }
  note_round_trip(done->round_trip_s);
  merge(done->actions);
}

void ActionQueue::maybe_request(const policy::ObservationMap& obs, double now, QueueStep& step) {
  if (static_cast<double>(step.depth) >= o_.refill_fraction * static_cast<double>(steps_)) return;
  if (now < retry_after_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (in_flight_) return;
  // The first step whose action can arrive in time: after the latency, never this step.
  const int64_t first =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(latency_estimate_s() * o_.fs)));
  pending_ = query(obs, now, first);
  in_flight_ = true;
  step.requested = true;
  wake_.notify_all();
}

QueueStep ActionQueue::next(const policy::ObservationMap& obs, double now) {
  QueueStep step;
  absorb(step, now);
  const double half_step = 0.5 / o_.fs;
  while (!queue_.empty() && queue_.front().t < now - half_step) queue_.pop_front();
  if (!queue_.empty() && queue_.front().t <= now + half_step) {
    last_ = std::move(queue_.front().a);
    queue_.pop_front();
  } else {
    step.held = true;
  }
  step.action = last_;
  step.depth = static_cast<int64_t>(queue_.size());
  maybe_request(obs, now, step);
  return step;
}

}  // namespace trajcat::serve
