#include "serve/inference_queue.h"

#include <algorithm>
#include <chrono>
#include <exception>

#include "trajcat/core/error.h"

namespace trajcat::serve {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

InferenceQueue::InferenceQueue(const std::string& policy_path, int workers, size_t max_pending,
                               size_t max_batch, uint64_t seed)
    : max_pending_(std::max<size_t>(1, max_pending)), max_batch_(std::max<size_t>(1, max_batch)) {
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

std::vector<InferenceQueue::Job> InferenceQueue::take_batch(const policy::Policy& policy) {
  std::vector<Job> batch;
  batch.push_back(std::move(jobs_.front()));
  jobs_.pop_front();
  const int64_t tokens = policy.target_tokens(batch.front().query.control_rate_hz);
  for (auto it = jobs_.begin(); it != jobs_.end() && batch.size() < max_batch_;) {
    if (policy.target_tokens(it->query.control_rate_hz) == tokens) {
      batch.push_back(std::move(*it));
      it = jobs_.erase(it);
    } else {
      ++it;
    }
  }
  return batch;
}

void InferenceQueue::work(policy::Policy& policy) {
  while (true) {
    std::vector<Job> batch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      ready_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping, nothing left
      batch = take_batch(policy);
    }
    answer(policy, batch);
  }
}

void InferenceQueue::answer(policy::Policy& policy, std::vector<Job>& jobs) {
  const double window = policy.config().window_s;
  std::vector<policy::Policy::TimedQuery> queries;
  for (Job& job : jobs) {
    const ActQuery& q = job.query;
    policy::Policy::TimedQuery t{&q.observation, q.task, q.control_rate_hz, {}, job.generator};
    for (double time : q.times_s) {
      // validate_query allowed a rounding tolerance at both ends of the window.
      t.times.push_back(std::clamp(time - q.observation_time_s, 0.0, window));
    }
    queries.push_back(std::move(t));
  }
  // Token policies (fast, vq) generate one query at a time anyway: answering each alone keeps
  // an undecodable prediction the error of its own query.
  const size_t group = policy.config().autoregressive() ? 1 : jobs.size();
  for (size_t first = 0; first < jobs.size(); first += group) {
    const std::vector<policy::Policy::TimedQuery> part(queries.begin() + first,
                                                       queries.begin() + first + group);
    try {
      std::vector<data::Array2f> actions = policy.act_at_batch(part);
      const double done = now_s();
      for (size_t i = 0; i < group; ++i) {
        Job& job = jobs[first + i];
        TimedActions out;
        out.actions = std::move(actions[i]);
        out.times_s = job.query.times_s;
        out.server_ms = 1000 * (done - job.queued_at);
        job.answer.set_value(std::move(out));
      }
    } catch (...) {
      for (size_t i = 0; i < group; ++i)
        jobs[first + i].answer.set_exception(std::current_exception());
    }
  }
}

}  // namespace trajcat::serve
