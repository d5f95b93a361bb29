#include "nn/fused_rotary.h"

#include <algorithm>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include "nn/kernel_switch.h"

namespace trajcat::nn {
namespace {

/// x as [P, B, H, L, h] rows: the element strides of its first four dims (last dim stride 1).
struct RowLayout {
  int64_t P, B, H, L, h;
  int64_t sP, sB, sH, sL;
  int64_t table_batch;  // 1 or B
};

RowLayout layout_of(const at::Tensor& x, const RotaryTable& table) {
  const bool stacked = x.dim() == 5;
  const int64_t o = stacked ? 1 : 0;
  return {
      stacked ? x.size(0) : 1,   x.size(o),   x.size(o + 1),   x.size(o + 2),   x.size(o + 3),
      stacked ? x.stride(0) : 0, x.stride(o), x.stride(o + 1), x.stride(o + 2), table.cos.size(0)};
}

/// out (contiguous [P, B, H, L, h]) = x rotated by +θ (sign 1) or −θ (sign −1, the transpose,
/// for the gradient): out_i = x_i c − s·x_{i+h/2}·sin, out_{i+h/2} = s·x_i·sin + x_{i+h/2} c.
void rotate(const float* x, const RowLayout& r, const float* cos, const float* sin, float sign,
            float* out) {
  const int64_t half = r.h / 2, rows = r.P * r.B * r.H * r.L;
  const int64_t grain = std::max<int64_t>(1, 8192 / std::max<int64_t>(r.h, 1));
  at::parallel_for(0, rows, grain, [&](int64_t begin, int64_t end) {
    for (int64_t row = begin; row < end; ++row) {
      const int64_t l = row % r.L, hd = (row / r.L) % r.H, b = (row / (r.L * r.H)) % r.B;
      const int64_t p = row / (r.L * r.H * r.B);
      const float* __restrict__ xr = x + p * r.sP + b * r.sB + hd * r.sH + l * r.sL;
      const int64_t t = (r.table_batch == 1 ? 0 : b) * r.L + l;
      const float* __restrict__ c = cos + t * half;
      const float* __restrict__ s = sin + t * half;
      float* __restrict__ o = out + row * r.h;
#pragma omp simd
      for (int64_t i = 0; i < half; ++i) {
        const float x1 = xr[i], x2 = xr[i + half], si = sign * s[i];
        o[i] = x1 * c[i] - x2 * si;
        o[i + half] = x1 * si + x2 * c[i];
      }
    }
  });
}

at::Tensor run(const at::Tensor& x, const RotaryTable& table, float sign) {
  at::Tensor out = at::empty(x.sizes(), x.options().memory_format(at::MemoryFormat::Contiguous));
  rotate(x.data_ptr<float>(), layout_of(x, table), table.cos.data_ptr<float>(),
         table.sin.data_ptr<float>(), sign, out.data_ptr<float>());
  return out;
}

class FusedRotationFunction : public torch::autograd::Function<FusedRotationFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x,
                            const at::Tensor& cos, const at::Tensor& sin) {
    ctx->save_for_backward({cos, sin});
    return run(x, RotaryTable{cos, sin}, 1.0f);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    // A rotation's transpose is the rotation by −θ.
    return {run(grads[0].contiguous(), RotaryTable{saved[0], saved[1]}, -1.0f), at::Tensor(),
            at::Tensor()};
  }
};

bool fused_rotation_enabled() {
  static const bool enabled = !switched_off("TRAJCAT_UNFUSED_ROTARY");
  return enabled;
}

bool cpu_float(const at::Tensor& t) {
  return t.defined() && t.is_cpu() && t.scalar_type() == at::kFloat;
}

}  // namespace

bool fused_rotation_applies(const at::Tensor& x, const RotaryTable& table) {
  return fused_rotation_enabled() && cpu_float(x) && (x.dim() == 4 || x.dim() == 5) &&
         x.stride(-1) == 1 && x.size(-1) % 2 == 0 && x.numel() > 0 && cpu_float(table.cos) &&
         cpu_float(table.sin) && table.cos.is_contiguous() && table.sin.is_contiguous() &&
         !table.cos.requires_grad() && !table.sin.requires_grad();
}

at::Tensor fused_rotation(const at::Tensor& x, const RotaryTable& table) {
  if (at::GradMode::is_enabled() && x.requires_grad()) {
    return FusedRotationFunction::apply(x, table.cos, table.sin);
  }
  return run(x, table, 1.0f);
}

}  // namespace trajcat::nn
