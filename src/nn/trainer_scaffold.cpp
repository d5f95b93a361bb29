#include "trajcat/nn/trainer_scaffold.h"

#include <algorithm>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <ATen/Parallel.h>
#include <c10/util/Exception.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/nn/archive.h"
#include "trajcat/nn/device.h"

namespace trajcat::nn {

int set_training_threads(int threads) {
  const int n =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(n);
  return n;
}

std::string metrics_path_for(const std::string& checkpoint) {
  std::filesystem::path p(checkpoint);
  return (p.parent_path() / (p.stem().string() + ".metrics.jsonl")).string();
}

std::mutex& seeding_mutex() {
  static std::mutex mutex;
  return mutex;
}

void set_learning_rate(torch::optim::AdamW& optimizer, double lr) {
  for (auto& group : optimizer.param_groups()) {
    static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
  }
}

void clear_gradients(torch::optim::Optimizer& optimizer) {
  for (auto& group : optimizer.param_groups()) {
    for (auto& p : group.params()) p.mutable_grad().reset();
  }
}

namespace {

/// Calls update(target, source) for every named parameter of `to` and the same-named one of
/// `from`, without autograd; `what` names the operation in the error on a missing parameter or
/// another shape.
template <class Update>
void for_each_parameter_pair(const torch::nn::Module& from, torch::nn::Module& to, const char* what,
                             Update&& update) {
  torch::NoGradGuard no_grad;
  const auto source = from.named_parameters();
  for (auto& p : to.named_parameters()) {
    const at::Tensor* s = source.find(p.key());
    TRAJCAT_CHECK(s != nullptr && s->sizes() == p.value().sizes(),
                  "{} parameters: '{}' is missing or has another shape", what, p.key());
    update(p.value(), *s);
  }
}

}  // namespace

void copy_parameters(const torch::nn::Module& from, torch::nn::Module& to) {
  for_each_parameter_pair(from, to, "copying",
                          [](at::Tensor& t, const at::Tensor& s) { t.copy_(s); });
}

double average_decay(double decay, int64_t updates) {
  const double u = static_cast<double>(std::max<int64_t>(updates, 0));
  return std::min(decay, (1.0 + u) / (10.0 + u));
}

void update_parameter_average(const torch::nn::Module& model, torch::nn::Module& average,
                              double decay) {
  for_each_parameter_pair(model, average, "averaging",
                          [&](at::Tensor& t, const at::Tensor& s) { t.lerp_(s, 1.0 - decay); });
}

namespace {

/// What differs between a recorded and a requested run identity, key by key: "steps 2000 then,
/// 4000 now; seed absent then, 1 now" (values cut short, at most kMaxNamed keys named).
std::string identity_differences(const nlohmann::json& recorded, const nlohmann::json& now) {
  constexpr size_t kMaxNamed = 4, kValueChars = 60;
  if (!recorded.is_object() || !now.is_object()) {
    return recorded.is_object() ? "no identity requested" : "no identity recorded";
  }
  auto shown = [&](const nlohmann::json& j, const std::string& key) {
    return j.contains(key) ? printable(j.at(key).dump(), kValueChars) : std::string("absent");
  };
  std::vector<std::string> keys;
  for (const auto& item : recorded.items()) {
    if (!now.contains(item.key()) || now.at(item.key()) != item.value()) keys.push_back(item.key());
  }
  for (const auto& item : now.items()) {
    if (!recorded.contains(item.key())) keys.push_back(item.key());
  }
  std::string out;
  for (size_t i = 0; i < keys.size() && i < kMaxNamed; ++i) {
    if (!out.empty()) out += "; ";
    out += fmt::format("{} {} then, {} now", printable(keys[i], kValueChars),
                       shown(recorded, keys[i]), shown(now, keys[i]));
  }
  if (keys.size() > kMaxNamed) out += fmt::format("; {} more", keys.size() - kMaxNamed);
  return out;
}

}  // namespace

ResumePoint check_resume(const std::string& path, const nlohmann::json& training,
                         const nlohmann::json& identity, const nlohmann::json& recorded_config,
                         const nlohmann::json& config) {
  const bool has_identity = training.is_object() && training.contains("identity");
  TRAJCAT_CHECK(has_identity && training["identity"] == identity,
                "--resume: '{}' was trained with other data or settings ({}); rerun without "
                "--resume or with the same flags",
                path,
                has_identity ? identity_differences(training["identity"], identity)
                             : std::string("no identity recorded"));
  TRAJCAT_CHECK(recorded_config == config, "--resume: '{}' has another model config", path);
  ResumePoint point;
  try {
    point.step = training.at("step").get<int64_t>();
    point.sampler_state = training.at("sampler_state").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    fail("--resume: '{}': training section: {}", path, describe_json_error(e));
  }
  TRAJCAT_CHECK(point.step >= 0, "--resume: '{}' records step {}", path, point.step);
  return point;
}

void load_optimizer_state(const std::optional<std::string>& state,
                          torch::optim::Optimizer& optimizer, const std::string& path) {
  TRAJCAT_CHECK(state.has_value(), "checkpoint '{}' holds no optimizer state: it cannot be resumed",
                path);
  auto archive = read_archive(*state, path, "optimizer");
  try {
    optimizer.load(archive);
  } catch (const c10::Error& e) {
    fail("checkpoint '{}': optimizer state does not match the model: {}", path,
         e.what_without_backtrace());
  }
  move_optimizer_state_to_parameters(optimizer);  // read onto the CPU; the model may be on a GPU
}

TrainingLoop::TrainingLoop(Options options)
    : options_(std::move(options)),
      last_(options_.stop_at > 0 ? std::min(options_.stop_at, options_.steps) : options_.steps),
      metrics_path_(metrics_path_for(options_.checkpoint)),
      progress_(options_.label, options_.steps, 5.0) {
  if (options_.writes) metrics_.emplace(metrics_path_, options_.resume, options_.start_step);
}

bool TrainingLoop::checkpoint_due(int64_t step) const {
  return step % options_.checkpoint_every == 0 || step == last_;
}

void TrainingLoop::log(int64_t step, const nlohmann::json& record,
                       const std::vector<std::pair<std::string, double>>& shown) {
  if (metrics_) metrics_->write(record);
  if (!options_.quiet) progress_.update(step, shown);
}

void TrainingLoop::finish() {
  if (!options_.quiet) progress_.finish();
}

}  // namespace trajcat::nn
