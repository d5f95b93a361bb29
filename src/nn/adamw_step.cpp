#include "trajcat/nn/adamw_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/optim/adamw.h>

// clip_grad.h uses torch::Tensor without including its definition: types.h first.
#include <torch/types.h>
// (a block of its own, so that include sorting keeps the order)
#include <torch/nn/utils/clip_grad.h>

#include "nn/kernel_switch.h"
#include "nn/optimizer_state_key.h"

namespace trajcat::nn {
namespace {

using torch::optim::AdamWOptions;
using torch::optim::AdamWParamState;

/// Elements per block of the concatenated parameters: the unit of the norm's partial sums
/// (fixed, so the norm is the same whatever the thread count) and of parallel work.
constexpr int64_t kBlock = 8192;

/// One parameter tensor's pointers and its group's step constants (libtorch's, in float).
struct Slot {
  float* p;
  const float* g;
  float* m;
  float* v;
  int64_t offset;  ///< first element in the concatenated index space
  int64_t n;
  float decay;  ///< 1 − lr · weight_decay
  float beta1, beta2, one_minus_beta1, one_minus_beta2;
  float sqrt_bias_correction2, neg_step_size, eps;
};

bool is_plain_float(const at::Tensor& t) {
  return t.defined() && t.is_cpu() && t.scalar_type() == at::kFloat && t.is_contiguous() &&
         t.layout() == at::kStrided;
}

/// Whether every parameter with a gradient (and its state, where it has one) can be fused.
bool fusable(torch::optim::AdamW& optimizer) {
  auto& state = optimizer.state();
  for (auto& group : optimizer.param_groups()) {
    if (static_cast<AdamWOptions&>(group.options()).amsgrad()) return false;
    for (const at::Tensor& p : group.params()) {
      const at::Tensor& g = p.grad();
      if (!g.defined()) continue;
      if (!is_plain_float(p) || !is_plain_float(g) || g.numel() != p.numel()) return false;
      auto it = state.find(optimizer_state_key(p));
      if (it == state.end()) continue;
      auto& s = static_cast<AdamWParamState&>(*it->second);
      if (!is_plain_float(s.exp_avg()) || !is_plain_float(s.exp_avg_sq()) ||
          s.exp_avg().numel() != p.numel() || s.exp_avg_sq().numel() != p.numel()) {
        return false;
      }
    }
  }
  return true;
}

/// Advances every state's step (creating the state as libtorch does on a first step) and
/// returns the slots with the step's constants.
std::vector<Slot> prepare(torch::optim::AdamW& optimizer) {
  auto& state = optimizer.state();
  std::vector<Slot> slots;
  int64_t offset = 0;
  for (auto& group : optimizer.param_groups()) {
    const auto& o = static_cast<AdamWOptions&>(group.options());
    for (const at::Tensor& p : group.params()) {
      if (!p.grad().defined() || p.numel() == 0) continue;
      auto it = state.find(optimizer_state_key(p));
      if (it == state.end()) {
        auto fresh = std::make_unique<AdamWParamState>();
        fresh->step(0);
        fresh->exp_avg(at::zeros_like(p, at::MemoryFormat::Preserve));
        fresh->exp_avg_sq(at::zeros_like(p, at::MemoryFormat::Preserve));
        it = state.emplace(optimizer_state_key(p), std::move(fresh)).first;
      }
      auto& s = static_cast<AdamWParamState&>(*it->second);
      s.step(s.step() + 1);
      const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
      const double bias_correction1 = 1 - std::pow(beta1, static_cast<double>(s.step()));
      const double bias_correction2 = 1 - std::pow(beta2, static_cast<double>(s.step()));
      Slot slot;
      slot.p = p.data_ptr<float>();
      slot.g = p.grad().data_ptr<float>();
      slot.m = s.exp_avg().data_ptr<float>();
      slot.v = s.exp_avg_sq().data_ptr<float>();
      slot.offset = offset;
      slot.n = p.numel();
      slot.decay = static_cast<float>(1 - o.lr() * o.weight_decay());
      slot.beta1 = static_cast<float>(beta1);
      slot.beta2 = static_cast<float>(beta2);
      slot.one_minus_beta1 = static_cast<float>(1 - beta1);
      slot.one_minus_beta2 = static_cast<float>(1 - beta2);
      slot.sqrt_bias_correction2 = static_cast<float>(std::sqrt(bias_correction2));
      slot.neg_step_size = static_cast<float>(-(o.lr() / bias_correction1));
      slot.eps = static_cast<float>(o.eps());
      slots.push_back(slot);
      offset += slot.n;
    }
  }
  return slots;
}

/// Calls f(slot, first, last) for the element ranges of block `b` (which may span slots).
template <class F>
void for_block(const std::vector<Slot>& slots, int64_t b, F&& f) {
  const int64_t begin = b * kBlock, end = begin + kBlock;
  auto it = std::upper_bound(slots.begin(), slots.end(), begin,
                             [](int64_t at, const Slot& s) { return at < s.offset; });
  for (--it; it != slots.end() && it->offset < end; ++it) {
    const int64_t first = std::max<int64_t>(begin, it->offset) - it->offset;
    const int64_t last = std::min<int64_t>(end, it->offset + it->n) - it->offset;
    f(*it, first, last);
  }
}

int64_t block_count(const std::vector<Slot>& slots) {
  const int64_t total = slots.back().offset + slots.back().n;
  return (total + kBlock - 1) / kBlock;
}

/// The L2 norm of all gradients: per-block sums in double, added in block order.
double gradient_norm(const std::vector<Slot>& slots) {
  const int64_t blocks = block_count(slots);
  std::vector<double> partial(static_cast<size_t>(blocks), 0.0);
  at::parallel_for(0, blocks, 4, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      double sum = 0.0;
      for_block(slots, b, [&](const Slot& s, int64_t first, int64_t last) {
        const float* __restrict__ g = s.g;
        float block_sum = 0.0f;
#pragma omp simd reduction(+ : block_sum)
        for (int64_t i = first; i < last; ++i) block_sum += g[i] * g[i];
        sum += block_sum;
      });
      partial[static_cast<size_t>(b)] = sum;
    }
  });
  double total = 0.0;
  for (double s : partial) total += s;
  return std::sqrt(total);
}

/// libtorch's AdamW update of elements [first, last) of one slot, the gradients scaled first.
void update(const Slot& s, int64_t first, int64_t last, float scale) {
  float* __restrict__ p = s.p;
  const float* __restrict__ g = s.g;
  float* __restrict__ m = s.m;
  float* __restrict__ v = s.v;
#pragma omp simd
  for (int64_t i = first; i < last; ++i) {
    const float grad = g[i] * scale;
    const float param = p[i] * s.decay;
    const float mean = m[i] * s.beta1 + s.one_minus_beta1 * grad;
    const float var = v[i] * s.beta2 + s.one_minus_beta2 * grad * grad;
    const float denom = std::sqrt(var) / s.sqrt_bias_correction2 + s.eps;
    m[i] = mean;
    v[i] = var;
    p[i] = param + s.neg_step_size * (mean / denom);
  }
}

/// clip_grad_norm_'s coefficient, in float as libtorch computes it: min(1, max / (norm + 1e-6)),
/// NaN when the norm is.
float clip_scale(double norm, double max_norm) {
  const float coef = static_cast<float>(max_norm) / (static_cast<float>(norm) + 1e-6f);
  if (std::isnan(coef)) return std::numeric_limits<float>::quiet_NaN();
  return std::min(coef, 1.0f);
}

double unfused_clip_and_step(torch::optim::AdamW& optimizer, double max_norm) {
  std::vector<at::Tensor> params;
  for (auto& group : optimizer.param_groups()) {
    for (const at::Tensor& p : group.params()) params.push_back(p);
  }
  const double norm = torch::nn::utils::clip_grad_norm_(params, max_norm);
  optimizer.step();
  return norm;
}

bool fused_adamw_enabled() {
  static const bool enabled = !switched_off("TRAJCAT_UNFUSED_ADAMW");
  return enabled;
}

}  // namespace

double clip_and_step(torch::optim::AdamW& optimizer, double max_norm) {
  if (!fused_adamw_enabled() || !fusable(optimizer)) {
    return unfused_clip_and_step(optimizer, max_norm);
  }
  at::NoGradGuard no_grad;
  const std::vector<Slot> slots = prepare(optimizer);
  if (slots.empty()) return 0.0;
  const double norm = gradient_norm(slots);
  const float scale = clip_scale(norm, max_norm);
  at::parallel_for(0, block_count(slots), 4, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      for_block(slots, b,
                [&](const Slot& s, int64_t first, int64_t last) { update(s, first, last, scale); });
    }
  });
  return norm;
}

}  // namespace trajcat::nn
