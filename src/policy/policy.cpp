#include "trajcat/policy/policy.h"

#include "trajcat/policy/camera_input.h"

#include <algorithm>
#include <cmath>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <c10/core/InferenceMode.h>
#include <torch/utils.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/device.h"
#include "trajcat/nn/inference_threads.h"
#include "trajcat/policy/flow_matching.h"

namespace trajcat::policy {

Policy Policy::load(const std::string& path, uint64_t seed, const std::string& device) {
  const c10::Device where = nn::parse_device(device);  // before the checkpoint is read
  Policy policy(load_policy_checkpoint(path), seed);
  policy.loaded_.model->to(where);
  return policy;
}

c10::Device Policy::device() const { return nn::module_device(*loaded_.model); }

Policy::Policy(LoadedPolicy loaded, uint64_t seed)
    : loaded_(std::move(loaded)), generator_(at::detail::createCPUGenerator(seed)) {}

void Policy::reseed(uint64_t seed) { generator_ = at::detail::createCPUGenerator(seed); }

void Policy::set_constrained_decoding(bool on) {
  TRAJCAT_CHECK(loaded_.config.autoregressive(),
                "constrained decoding applies to fast and vq policies, not to a {} policy",
                loaded_.config.representation);
  loaded_.config.constrained_decoding = on;
}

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
  const int64_t tokens = static_cast<int64_t>(c.obs.size() + c.cameras.size()) + 2 + L;
  return nn::product_flops(tokens, c.d_model, std::max<int64_t>(3, c.ffn_mult) * c.d_model);
}

at::Tensor Policy::model_input(const std::vector<const ObservationMap*>& obs) const {
  const PolicyConfig& c = loaded_.config;
  const auto B = static_cast<int64_t>(obs.size());
  std::vector<float> values;
  values.reserve(static_cast<size_t>(B * c.input_dim()));
  for (const ObservationMap* map : obs) {
    std::vector<float> row = observation_vector(*map, c.obs);
    loaded_.obs_normalizer.normalize(row.data(), 1);
    append_camera_inputs(*map, c, row);
    values.insert(values.end(), row.begin(), row.end());
  }
  return at::from_blob(values.data(), {B, c.input_dim()}, at::kFloat).clone();
}

at::Tensor Policy::sample_targets(const std::vector<const ObservationMap*>& obs,
                                  const std::vector<double>& fs,
                                  const std::vector<std::string>& tasks,
                                  const std::vector<at::Generator*>& generators) {
  const PolicyConfig& c = loaded_.config;
  const int64_t B = static_cast<int64_t>(obs.size());
  const int64_t L = target_tokens(fs[0]);
  std::vector<int64_t> task_ids;
  std::vector<at::Tensor> noise;
  for (int64_t b = 0; b < B; ++b) {
    TRAJCAT_CHECK(target_tokens(fs[b]) == L,
                  "policy: query {} at {} Hz predicts {} tokens, the batch {} (raw policies batch "
                  "one chunk length)",
                  b, fs[b], target_tokens(fs[b]), L);
    task_ids.push_back(c.task_index(tasks[b]));
    noise.push_back(at::randn({1, L, c.target_dim}, *generators[b], at::kFloat));
  }
  const c10::Device d = device();  // inputs and noise are made on the CPU (seeded there)
  const at::Tensor o = model_input(obs).to(d);
  const at::Tensor t = at::tensor(task_ids, at::kLong).to(d);
  const at::Tensor rate = at::tensor(fs, at::kDouble).to(at::kFloat).to(d);
  PolicyNet& model = loaded_.model;
  // Observation, task, rate and position embeddings are computed once for all Euler steps.
  const PolicyConditioning conditioning = model->condition(o, t, rate, L);
  return euler_sample(
             [&](const at::Tensor& x_tau, const at::Tensor& tau) {
               return model->forward(conditioning, x_tau, tau);
             },
             at::cat(noise, 0).to(d), c.flow.sample_steps)
      .cpu();
}

at::Tensor Policy::generate_tokens(const ObservationMap& obs, double fs, const std::string& task,
                                   at::Generator& generator) {
  const PolicyConfig& c = loaded_.config;
  const c10::Device d = device();
  const at::Tensor o = model_input({&obs}).to(d);
  const at::Tensor t = at::tensor(std::vector<int64_t>{c.task_index(task)}, at::kLong).to(d);
  const at::Tensor rate = at::tensor(std::vector<float>{static_cast<float>(fs)}, at::kFloat).to(d);
  PolicyNet& model = loaded_.model;
  std::vector<int64_t> stream = {model->start_token()};
  while (static_cast<int64_t>(stream.size()) <= c.target_tokens) {
    const at::Tensor input = at::tensor(stream, at::kLong).unsqueeze(0).to(d);
    at::Tensor logits = model->token_logits(o, t, rate, input)[0][-1].cpu().clone();  // [V + 1]
    if (c.constrained_decoding) {
      loaded_.representation->mask_next_token({stream.begin() + 1, stream.end()}, fs, steps_for(fs),
                                              logits);
    }
    const int64_t next = c.temperature > 0 ? at::multinomial(at::softmax(logits / c.temperature, 0),
                                                             1, false, generator)
                                                 .item<int64_t>()
                                           : logits.argmax().item<int64_t>();
    stream.push_back(next);
    if (next == model->stop_token()) break;
  }
  std::vector<float> ids(stream.begin() + 1, stream.end());
  return at::tensor(ids, at::kFloat).unsqueeze(1);
}

std::vector<at::Tensor> Policy::predict(const std::vector<const ObservationMap*>& obs,
                                        const std::vector<double>& fs,
                                        const std::vector<std::string>& tasks,
                                        const std::vector<at::Generator*>& generators) {
  std::vector<at::Tensor> out;
  if (loaded_.config.autoregressive()) {
    for (size_t q = 0; q < obs.size(); ++q) {
      out.push_back(generate_tokens(*obs[q], fs[q], tasks[q], *generators[q]));
    }
    return out;
  }
  const at::Tensor x = sample_targets(obs, fs, tasks, generators);
  for (int64_t b = 0; b < x.size(0); ++b) out.push_back(x[b]);
  return out;
}

data::Array2f Policy::act(const ObservationMap& obs, double fs, const std::string& task) {
  // The result leaves as an array: InferenceMode (no autograd bookkeeping at all) is safe here.
  c10::InferenceMode inference;
  nn::InferenceThreads threads(product_flops(fs));
  const std::vector<at::Tensor> x = predict({&obs}, {fs}, {task}, {&generator_});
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
  const std::vector<at::Tensor> x =
      predict({&obs}, {fs}, {task}, {generator ? generator : &generator_});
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
  const std::vector<at::Tensor> x = predict(obs, rates, tasks, generators);
  for (size_t q = 0; q < queries.size(); ++q) {
    const double fs = queries[q].fs;
    out.push_back(loaded_.representation->decode_at(x[q], fs, steps_for(fs), queries[q].times));
  }
  return out;
}

RecedingHorizon::RecedingHorizon(Policy& policy, double fs, int64_t execute, std::string task)
    : policy_(policy), fs_(fs), task_(std::move(task)) {
  const int64_t n = policy_.steps_for(fs);
  execute_ = execute > 0 ? std::min(execute, n) : std::max<int64_t>(1, n / 2);
  const nlohmann::json& training = policy_.training();
  const nlohmann::json kinds = training.is_object() && training.contains("action_kinds")
                                   ? training.at("action_kinds")
                                   : nlohmann::json::array();
  delta_dims_.assign(static_cast<size_t>(policy_.config().action_dim), false);
  for (size_t d = 0; d < delta_dims_.size() && d < kinds.size(); ++d) {
    delta_dims_[d] = kinds[d].is_string() && kinds[d].get<std::string>() == "delta";
  }
}

void RecedingHorizon::reset() {
  chunk_ = {};
  last_.clear();
  cursor_ = 0;
}

data::Array2f RecedingHorizon::hold_chunk() const {
  const int64_t D = policy_.config().action_dim;
  data::Array2f hold(execute_, D);
  for (int64_t t = 0; t < execute_; ++t) {
    for (int64_t d = 0; d < D; ++d) {
      const size_t k = static_cast<size_t>(d);
      hold.at(t, d) = delta_dims_[k] || last_.size() != delta_dims_.size() ? 0.0f : last_[k];
    }
  }
  return hold;
}

std::vector<float> RecedingHorizon::next(const ObservationMap& obs) {
  if (chunk_.rows == 0 || cursor_ >= execute_) {
    try {
      chunk_ = policy_.act(obs, fs_, task_);
    } catch (const UndecodableTokens&) {
      chunk_ = hold_chunk();
      ++undecodable_;
    }
    cursor_ = 0;
    ++predictions_;
  }
  const float* row = chunk_.row(cursor_++);
  last_.assign(row, row + chunk_.cols);
  return last_;
}

}  // namespace trajcat::policy
