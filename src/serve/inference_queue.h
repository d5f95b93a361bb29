#pragma once
/// The server's bounded request queue: handlers submit validated queries, `workers` threads
/// (each with its own copy of the policy) answer them in arrival order. A worker takes the
/// oldest query and up to max_batch − 1 more waiting that predict as many tokens (any rate for
/// cat and codec policies, the same chunk length for raw ones), and answers them in one
/// batched prediction (Policy::act_at_batch). A full queue refuses the submission
/// instead of growing (the server answers RESOURCE_EXHAUSTED).
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <ATen/core/Generator.h>

#include "trajcat/policy/policy.h"
#include "trajcat/serve/act_query.h"

namespace trajcat::serve {

class InferenceQueue {
 public:
  /// Loads the policy once per worker from `policy_path`. Throws trajcat::Error as
  /// Policy::load does.
  InferenceQueue(const std::string& policy_path, int workers, size_t max_pending, size_t max_batch,
                 uint64_t seed);
  ~InferenceQueue();
  InferenceQueue(const InferenceQueue&) = delete;
  InferenceQueue& operator=(const InferenceQueue&) = delete;

  /// Queues a validated query. `generator` (may be null: the worker's own) must outlive the
  /// answer. Returns an invalid future when max_pending queries are already waiting.
  std::future<TimedActions> submit(ActQuery query, at::Generator* generator);
  /// Stops the workers after the queued queries (their futures are answered).
  void stop();

  const policy::PolicyConfig& config() const { return config_; }
  const nlohmann::json& training() const { return training_; }
  size_t pending() const;

 private:
  struct Job {
    ActQuery query;
    at::Generator* generator = nullptr;
    std::promise<TimedActions> answer;
    double queued_at = 0;  ///< steady clock, s
  };
  void work(policy::Policy& policy);
  /// The oldest job and those waiting that batch with it, at most max_batch_ (lock held).
  std::vector<Job> take_batch(const policy::Policy& policy);
  static void answer(policy::Policy& policy, std::vector<Job>& jobs);

  policy::PolicyConfig config_;
  nlohmann::json training_;
  std::vector<std::unique_ptr<policy::Policy>> policies_;
  std::vector<std::thread> threads_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Job> jobs_;
  size_t max_pending_;
  size_t max_batch_;
  bool stopping_ = false;
};

}  // namespace trajcat::serve
