#include "trajcat/policy/policy.h"

#include <algorithm>
#include <cmath>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <c10/core/InferenceMode.h>
#include <torch/utils.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/inference_threads.h"
#include "trajcat/policy/flow_matching.h"

namespace trajcat::policy {

Policy Policy::load(const std::string& path, uint64_t seed) {
  return Policy(load_policy_checkpoint(path), seed);
}

Policy::Policy(LoadedPolicy loaded, uint64_t seed)
    : loaded_(std::move(loaded)), generator_(at::detail::createCPUGenerator(seed)) {}

void Policy::reseed(uint64_t seed) { generator_ = at::detail::createCPUGenerator(seed); }

int64_t Policy::steps_for(double fs) const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "policy: impossible control rate {} Hz", fs);
  const int64_t n = std::llround(fs * loaded_.config.window_s);
  TRAJCAT_CHECK(n >= 1, "policy: {} Hz × {} s window gives no steps", fs, loaded_.config.window_s);
  return n;
}

int64_t Policy::target_tokens(double fs) const {
  return loaded_.config.representation == "raw" ? steps_for(fs) : loaded_.config.target_tokens;
}

double Policy::product_flops(double fs) const {
  // Batch-1 products of a few MFLOP: one thread (nn/inference_threads.h).
  const PolicyConfig& c = loaded_.config;
  const int64_t L = target_tokens(fs);
  const int64_t tokens = static_cast<int64_t>(c.obs.size()) + 2 + L;
  return nn::product_flops(tokens, c.d_model, std::max<int64_t>(3, c.ffn_mult) * c.d_model);
}

at::Tensor Policy::sample_targets(const std::vector<const ObservationMap*>& obs,
                                  const std::vector<double>& fs,
                                  const std::vector<std::string>& tasks,
                                  const std::vector<at::Generator*>& generators) {
  const PolicyConfig& c = loaded_.config;
  const int64_t B = static_cast<int64_t>(obs.size());
  const int64_t L = target_tokens(fs[0]);
  std::vector<float> values;
  values.reserve(static_cast<size_t>(B * c.obs_dim()));
  std::vector<int64_t> task_ids;
  std::vector<at::Tensor> noise;
  for (int64_t b = 0; b < B; ++b) {
    TRAJCAT_CHECK(target_tokens(fs[b]) == L,
                  "policy: query {} at {} Hz predicts {} tokens, the batch {} (raw policies batch "
                  "one chunk length)",
                  b, fs[b], target_tokens(fs[b]), L);
    const std::vector<float> v = observation_vector(*obs[b], c.obs);
    values.insert(values.end(), v.begin(), v.end());
    task_ids.push_back(c.task_index(tasks[b]));
    noise.push_back(at::randn({1, L, c.target_dim}, *generators[b], at::kFloat));
  }
  loaded_.obs_normalizer.normalize(values.data(), B);
  const at::Tensor o = at::from_blob(values.data(), {B, c.obs_dim()}, at::kFloat).clone();
  const at::Tensor t = at::tensor(task_ids, at::kLong);
  const at::Tensor rate = at::tensor(fs, at::kDouble).to(at::kFloat);
  PolicyNet& model = loaded_.model;
  // Observation, task, rate and position embeddings are computed once for all Euler steps.
  const PolicyConditioning conditioning = model->condition(o, t, rate, L);
  return euler_sample(
      [&](const at::Tensor& x_tau, const at::Tensor& tau) {
        return model->forward(conditioning, x_tau, tau);
      },
      at::cat(noise, 0), c.flow.sample_steps);
}

data::Array2f Policy::act(const ObservationMap& obs, double fs, const std::string& task) {
  // The result leaves as an array: InferenceMode (no autograd bookkeeping at all) is safe here.
  c10::InferenceMode inference;
  nn::InferenceThreads threads(product_flops(fs));
  const at::Tensor x = sample_targets({&obs}, {fs}, {task}, {&generator_});
  return loaded_.representation->decode(x[0], fs, steps_for(fs));
}

void Policy::check_times(const std::vector<double>& times) const {
  const double window = loaded_.config.window_s;
  for (size_t i = 0; i < times.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(times[i]) && times[i] >= 0 && times[i] <= window + 1e-9,
                  "policy: action time {} is {} s after the observation (expected 0 to the {} s "
                  "window)",
                  i, times[i], window);
  }
}

data::Array2f Policy::act_at(const ObservationMap& obs, double fs, const std::vector<double>& times,
                             const std::string& task, at::Generator* generator) {
  check_times(times);
  c10::InferenceMode inference;
  nn::InferenceThreads threads(product_flops(fs));
  const at::Tensor x = sample_targets({&obs}, {fs}, {task}, {generator ? generator : &generator_});
  return loaded_.representation->decode_at(x[0], fs, steps_for(fs), times);
}

std::vector<data::Array2f> Policy::act_at_batch(const std::vector<TimedQuery>& queries) {
  std::vector<const ObservationMap*> obs;
  std::vector<double> rates;
  std::vector<std::string> tasks;
  std::vector<at::Generator*> generators;
  double flops = 0;
  for (size_t q = 0; q < queries.size(); ++q) {
    try {
      TRAJCAT_CHECK(queries[q].obs != nullptr, "no observation");
      check_times(queries[q].times);
      flops += product_flops(queries[q].fs);
    } catch (const Error& e) {
      fail("query {} of the batch: {}", q, e.what());
    }
    obs.push_back(queries[q].obs);
    rates.push_back(queries[q].fs);
    tasks.push_back(queries[q].task);
    generators.push_back(queries[q].generator ? queries[q].generator : &generator_);
  }
  std::vector<data::Array2f> out;
  if (queries.empty()) return out;
  c10::InferenceMode inference;
  // The batch's products are B times larger: InferenceThreads picks the threads for that.
  nn::InferenceThreads threads(flops);
  const at::Tensor x = sample_targets(obs, rates, tasks, generators);
  for (size_t q = 0; q < queries.size(); ++q) {
    const double fs = queries[q].fs;
    out.push_back(loaded_.representation->decode_at(x[static_cast<int64_t>(q)], fs, steps_for(fs),
                                                    queries[q].times));
  }
  return out;
}

RecedingHorizon::RecedingHorizon(Policy& policy, double fs, int64_t execute, std::string task)
    : policy_(policy), fs_(fs), task_(std::move(task)) {
  const int64_t n = policy_.steps_for(fs);
  execute_ = execute > 0 ? std::min(execute, n) : std::max<int64_t>(1, n / 2);
}

void RecedingHorizon::reset() {
  chunk_ = {};
  cursor_ = 0;
}

std::vector<float> RecedingHorizon::next(const ObservationMap& obs) {
  if (chunk_.rows == 0 || cursor_ >= execute_) {
    chunk_ = policy_.act(obs, fs_, task_);
    cursor_ = 0;
    ++predictions_;
  }
  const float* row = chunk_.row(cursor_++);
  return {row, row + chunk_.cols};
}

}  // namespace trajcat::policy
