#include "nn/fused_rms_norm.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include "nn/kernel_switch.h"

namespace trajcat::nn {
namespace {

/// Rows per parallel task: enough work per thread to pay for the fork.
int64_t grain(int64_t D) { return std::max<int64_t>(1, 16384 / std::max<int64_t>(D, 1)); }

/// y = x · r · w per row, r = 1 / sqrt(mean(x²) + eps) stored in inv_rms [rows].
void forward_rows(const float* x, const float* w, float* y, float* inv_rms, int64_t rows, int64_t D,
                  float eps) {
  at::parallel_for(0, rows, grain(D), [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float* __restrict__ xr = x + r * D;
      float* __restrict__ yr = y + r * D;
      float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
      for (int64_t d = 0; d < D; ++d) sum += xr[d] * xr[d];
      const float inv = 1.0f / std::sqrt(sum / static_cast<float>(D) + eps);
      inv_rms[r] = inv;
#pragma omp simd
      for (int64_t d = 0; d < D; ++d) yr[d] = xr[d] * inv * w[d];
    }
  });
}

/// With g = dy · w: dx = r · g − x · r³ · mean(g · x); dw = Σ_rows dy · x · r (per-thread
/// partial sums in dw_parts [threads, D], added here).
void backward_rows(const float* x, const float* w, const float* inv_rms, const float* dy, float* dx,
                   float* dw, int64_t rows, int64_t D) {
  const int64_t threads = at::get_num_threads();
  std::vector<float> dw_parts(static_cast<size_t>(threads * D), 0.0f);
  at::parallel_for(0, rows, grain(D), [&](int64_t begin, int64_t end) {
    float* __restrict__ part = dw_parts.data() + at::get_thread_num() * D;
    for (int64_t r = begin; r < end; ++r) {
      const float* __restrict__ xr = x + r * D;
      const float* __restrict__ dyr = dy + r * D;
      float* __restrict__ dxr = dx + r * D;
      const float inv = inv_rms[r];
      float dot = 0.0f;
#pragma omp simd reduction(+ : dot)
      for (int64_t d = 0; d < D; ++d) dot += dyr[d] * w[d] * xr[d];
      const float c = inv * inv * inv * dot / static_cast<float>(D);
#pragma omp simd
      for (int64_t d = 0; d < D; ++d) {
        dxr[d] = inv * dyr[d] * w[d] - c * xr[d];
        part[d] += dyr[d] * xr[d] * inv;
      }
    }
  });
  for (int64_t d = 0; d < D; ++d) dw[d] = 0.0f;
  for (int64_t t = 0; t < threads; ++t) {
    for (int64_t d = 0; d < D; ++d) dw[d] += dw_parts[static_cast<size_t>(t * D + d)];
  }
}

/// The forward pass on contiguous copies: y [..., D] and inv_rms [rows].
std::pair<at::Tensor, at::Tensor> run_forward(const at::Tensor& x, const at::Tensor& w,
                                              double eps) {
  const int64_t D = x.size(-1), rows = x.numel() / std::max<int64_t>(D, 1);
  at::Tensor y = at::empty_like(x);
  at::Tensor inv_rms = at::empty({rows}, x.options());
  forward_rows(x.data_ptr<float>(), w.data_ptr<float>(), y.data_ptr<float>(),
               inv_rms.data_ptr<float>(), rows, D, static_cast<float>(eps));
  return {y, inv_rms};
}

class FusedRmsNormFunction : public torch::autograd::Function<FusedRmsNormFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x,
                            const at::Tensor& weight, double eps) {
    at::Tensor xc = x.contiguous(), wc = weight.contiguous();
    auto [y, inv_rms] = run_forward(xc, wc, eps);
    ctx->save_for_backward({xc, wc, inv_rms});
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor &x = saved[0], &w = saved[1], &inv_rms = saved[2];
    at::Tensor dy = grads[0].contiguous();
    at::Tensor dx = at::empty_like(x), dw = at::empty_like(w);
    const int64_t D = x.size(-1);
    backward_rows(x.data_ptr<float>(), w.data_ptr<float>(), inv_rms.data_ptr<float>(),
                  dy.data_ptr<float>(), dx.data_ptr<float>(), dw.data_ptr<float>(), inv_rms.numel(),
                  D);
    return {dx, dw, at::Tensor()};
  }
};

bool fused_rms_norm_enabled() {
  static const bool enabled = !switched_off("TRAJCAT_UNFUSED_RMS_NORM");
  return enabled;
}

}  // namespace

bool fused_rms_norm_applies(const at::Tensor& x, const at::Tensor& weight) {
  return fused_rms_norm_enabled() && x.defined() && x.dim() >= 1 && x.is_cpu() &&
         x.scalar_type() == at::kFloat && weight.is_cpu() && weight.scalar_type() == at::kFloat &&
         weight.dim() == 1 && weight.size(0) == x.size(-1) && x.numel() > 0;
}

at::Tensor fused_rms_norm(const at::Tensor& x, const at::Tensor& weight, double eps) {
  const bool differentiable =
      at::GradMode::is_enabled() && (x.requires_grad() || weight.requires_grad());
  if (differentiable) return FusedRmsNormFunction::apply(x, weight, eps);
  return run_forward(x.contiguous(), weight.contiguous(), eps).first;
}

}  // namespace trajcat::nn
