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

double Policy::product_flops(double fs) const {
  // Batch-1 products of a few MFLOP: one thread (nn/inference_threads.h).
  const PolicyConfig& c = loaded_.config;
  const int64_t L = c.representation == "raw" ? steps_for(fs) : c.target_tokens;
  const int64_t tokens = static_cast<int64_t>(c.obs.size()) + 2 + L;
  return nn::product_flops(tokens, c.d_model, std::max<int64_t>(3, c.ffn_mult) * c.d_model);
}

at::Tensor Policy::sample_targets(const ObservationMap& obs, double fs, const std::string& task,
                                  at::Generator& generator) {
  const int64_t n = steps_for(fs);
  const PolicyConfig& c = loaded_.config;
  std::vector<float> values = observation_vector(obs, c.obs);
  loaded_.obs_normalizer.normalize(values.data(), 1);
  const int64_t task_id = c.task_index(task);
  const int64_t L = c.representation == "raw" ? n : c.target_tokens;

  const at::Tensor o = at::from_blob(values.data(), {1, c.obs_dim()}, at::kFloat).clone();
  const at::Tensor t = at::full({1}, task_id, at::kLong);
  const at::Tensor rate = at::full({1}, fs, at::kFloat);
  const at::Tensor noise = at::randn({1, L, c.target_dim}, generator, at::kFloat);
  PolicyNet& model = loaded_.model;
  // Observation, task, rate and position embeddings are computed once for all Euler steps.
  const PolicyConditioning conditioning = model->condition(o, t, rate, L);
  const at::Tensor x =
      euler_sample([&](const at::Tensor& x_tau,
                       const at::Tensor& tau) { return model->forward(conditioning, x_tau, tau); },
                   noise, c.flow.sample_steps);
  return x[0];
}

data::Array2f Policy::act(const ObservationMap& obs, double fs, const std::string& task) {
  // The result leaves as an array: InferenceMode (no autograd bookkeeping at all) is safe here.
  c10::InferenceMode inference;
  nn::InferenceThreads threads(product_flops(fs));
  const at::Tensor x = sample_targets(obs, fs, task, generator_);
  return loaded_.representation->decode(x, fs, steps_for(fs));
}

data::Array2f Policy::act_at(const ObservationMap& obs, double fs,
                             const std::vector<double>& times, const std::string& task,
                             at::Generator* generator) {
  const double window = loaded_.config.window_s;
  for (size_t i = 0; i < times.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(times[i]) && times[i] >= 0 && times[i] <= window + 1e-9,
                  "policy: action time {} is {} s after the observation (expected 0 to the {} s "
                  "window)",
                  i, times[i], window);
  }
  c10::InferenceMode inference;
  nn::InferenceThreads threads(product_flops(fs));
  const at::Tensor x = sample_targets(obs, fs, task, generator ? *generator : generator_);
  return loaded_.representation->decode_at(x, fs, steps_for(fs), times);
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
