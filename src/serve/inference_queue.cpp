#include "serve/inference_queue.h"

#include <algorithm>
#include <chrono>
#include <exception>

#include "trajcat/core/error.h"

namespace trajcat::serve {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

InferenceQueue::InferenceQueue(const std::string& policy_path, int workers, size_t max_pending,
                               uint64_t seed)
    : max_pending_(std::max<size_t>(1, max_pending)) {
  TRAJCAT_CHECK(workers >= 1, "serve: {} workers (expected at least 1)", workers);
  for (int w = 0; w < workers; ++w) {
    policies_.push_back(std::make_unique<policy::Policy>(
        policy::Policy::load(policy_path, seed + static_cast<uint64_t>(w))));
  }
  config_ = policies_[0]->config();
  training_ = policies_[0]->training();
  for (auto& p : policies_) {
    threads_.emplace_back([this, policy = p.get()] { work(*policy); });
  }
}

InferenceQueue::~InferenceQueue() { stop(); }

void InferenceQueue::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
}

size_t InferenceQueue::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return jobs_.size();
}

std::future<TimedActions> InferenceQueue::submit(ActQuery query, at::Generator* generator) {
  Job job;
  job.query = std::move(query);
  job.generator = generator;
  job.queued_at = now_s();
  std::future<TimedActions> future = job.answer.get_future();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ || jobs_.size() >= max_pending_) return {};
    jobs_.push_back(std::move(job));
  }
  ready_.notify_one();
  return future;
}

void InferenceQueue::work(policy::Policy& policy) {
  while (true) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, nothing left
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    try {
      job.answer.set_value(answer(policy, job));
    } catch (...) {
      job.answer.set_exception(std::current_exception());
    }
  }
}

TimedActions InferenceQueue::answer(policy::Policy& policy, Job& job) {
  const ActQuery& q = job.query;
  const double window = policy.config().window_s;
  std::vector<double> offsets(q.times_s.size());
  for (size_t i = 0; i < offsets.size(); ++i) {
    // validate_query allowed a rounding tolerance at both ends of the window.
    offsets[i] = std::clamp(q.times_s[i] - q.observation_time_s, 0.0, window);
  }
  TimedActions out;
  out.actions = policy.act_at(q.observation, q.control_rate_hz, offsets, q.task, job.generator);
  out.times_s = q.times_s;
  out.server_ms = 1000 * (now_s() - job.queued_at);
  return out;
}

}  // namespace trajcat::serve
