#include "trajcat/nn/device.h"

#include <optional>

#include <torch/cuda.h>
#include <torch/optim/adamw.h>

#include "nn/optimizer_state_key.h"
#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"

namespace trajcat::nn {
namespace {

/// Moves AdamW's moments to `device`; false if `state` is another optimizer's.
bool move_adamw_moments(torch::optim::OptimizerParamState& state, const c10::Device& device) {
  auto* s = dynamic_cast<torch::optim::AdamWParamState*>(&state);
  if (s == nullptr) return false;
  if (s->exp_avg().defined()) s->exp_avg(s->exp_avg().to(device));
  if (s->exp_avg_sq().defined()) s->exp_avg_sq(s->exp_avg_sq().to(device));
  if (s->max_exp_avg_sq().defined()) s->max_exp_avg_sq(s->max_exp_avg_sq().to(device));
  return true;
}

/// The device of the first parameter in parameters()' order (own parameters, then each child's,
/// depth first), without collecting them all; nullopt for a module without parameters.
std::optional<c10::Device> first_parameter_device(const torch::nn::Module& module) {
  for (const auto& p : module.named_parameters(/*recurse=*/false)) return p.value().device();
  for (const auto& child : module.children()) {
    if (auto device = first_parameter_device(*child)) return device;
  }
  return std::nullopt;
}

}  // namespace

c10::Device parse_device(const std::string& name, const std::string& flag_name) {
  const std::string flag = flag_name.empty() ? std::string() : flag_name + " ";
  std::optional<c10::Device> device;
  try {
    device.emplace(name);
  } catch (const c10::Error&) {
    fail("{}'{}': not a device (expected cpu, cuda or cuda:N)", flag, printable(name, 80));
  }
  if (device->is_cpu()) return *device;
  TRAJCAT_CHECK(device->is_cuda(), "{}'{}': trajcat runs on cpu or cuda devices only", flag,
                printable(name, 80));
  TRAJCAT_CHECK(torch::cuda::is_available(),
                "{}{}: this libtorch cannot use CUDA (a CPU-only build, as Debian's "
                "libtorch-dev, or no GPU visible); build against a CUDA libtorch "
                "(-DCMAKE_PREFIX_PATH) on a machine with a GPU, or use --device cpu",
                flag, printable(name, 80));
  const int64_t count = static_cast<int64_t>(torch::cuda::device_count());
  TRAJCAT_CHECK(!device->has_index() || device->index() < count,
                "{}{}: only {} CUDA device(s) visible", flag, printable(name, 80), count);
  return *device;
}

at::Tensor to_device(const at::Tensor& t, const c10::Device& device) {
  return t.defined() ? t.to(device) : t;
}

c10::Device module_device(const torch::nn::Module& module) {
  return first_parameter_device(module).value_or(c10::Device(c10::kCPU));
}

void move_optimizer_state_to_parameters(torch::optim::Optimizer& optimizer) {
  auto& states = optimizer.state();
  for (const auto& group : optimizer.param_groups()) {
    for (const auto& parameter : group.params()) {
      auto it = states.find(optimizer_state_key(parameter));
      if (it == states.end()) continue;
      const c10::Device device = parameter.device();
      if (move_adamw_moments(*it->second, device)) continue;
      TRAJCAT_CHECK(device.is_cpu(),
                    "optimizer state: cannot move this optimizer's state to {} (AdamW only)",
                    device.str());
    }
  }
}

}  // namespace trajcat::nn
