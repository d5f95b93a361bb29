#include "nn/fused_attention.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include "nn/kernel_switch.h"
#include "nn/vector8.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

// The products are register-blocked axpys over 8-float vectors (nn/vector8.h) and the
// softmax's exp is a polynomial on the same vectors, so nothing depends on -ffast-math.

namespace trajcat::nn {
namespace {

/// One sequence's tensors, row-major: q, y, dq [Lq, h]; k, v, dk, dv [Lk, h]; p, bias [Lq, Lk].
struct Matrix {
  const float* q;
  const float* k;
  const float* v;
  const float* bias;  // nullptr: none
  float* p;
  int64_t Lq;
  int64_t Lk;
  int64_t h;
  float scale;
};

/// Columns padded to a multiple of this many lanes (one AVX register of floats).
constexpr int64_t kLanes = 8;

int64_t padded(int64_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

/// dst [h, Lp] = srcᵀ for src [L, h], columns L..Lp zero.
TRAJCAT_INLINE void transpose_padded(const float* __restrict__ src, float* __restrict__ dst,
                                     int64_t L, int64_t h) {
  const int64_t Lp = padded(L);
  for (int64_t c = 0; c < h; ++c) {
    for (int64_t r = 0; r < L; ++r) dst[c * Lp + r] = src[r * h + c];
    for (int64_t r = L; r < Lp; ++r) dst[c * Lp + r] = 0.0f;
  }
}

using simd::f8;
using simd::i8;
using simd::load8;
using simd::store8;

/// out[n] (+)= Σ_r w[r · ws] · x[r · xs + n] for n < 8·B, the sums held in B registers across
/// r (B independent FMA chains).
template <int B>
TRAJCAT_INLINE void weighted_rows_block(const float* __restrict__ w, int64_t ws,
                                        const float* __restrict__ x, int64_t xs, int64_t rows,
                                        float* __restrict__ out, bool accumulate) {
  f8 acc[B];
  for (int b = 0; b < B; ++b) acc[b] = accumulate ? load8(out + 8 * b) : f8{};
  for (int64_t r = 0; r < rows; ++r) {
    const f8 a = f8{} + w[r * ws];
    const float* __restrict__ xr = x + r * xs;
    for (int b = 0; b < B; ++b) acc[b] += a * load8(xr + 8 * b);
  }
  for (int b = 0; b < B; ++b) store8(out + 8 * b, acc[b]);
}

/// out[n] (+)= Σ_r w[r · ws] · x[r · xs + n] for n < width: blocks of 32 and 8 lanes, then a
/// scalar tail.
TRAJCAT_INLINE void weighted_rows(const float* __restrict__ w, int64_t ws,
                                  const float* __restrict__ x, int64_t xs, int64_t rows,
                                  float* __restrict__ out, int64_t width, bool accumulate) {
  int64_t n = 0;
  for (; n + 32 <= width; n += 32) {
    weighted_rows_block<4>(w, ws, x + n, xs, rows, out + n, accumulate);
  }
  for (; n + 8 <= width; n += 8)
    weighted_rows_block<1>(w, ws, x + n, xs, rows, out + n, accumulate);
  for (; n < width; ++n) {
    float acc = accumulate ? out[n] : 0.0f;
    for (int64_t r = 0; r < rows; ++r) acc += w[r * ws] * x[r * xs + n];
    out[n] = acc;
  }
}

/// e^x for x ≤ 0 (softmax after subtracting the row maximum), 0 below −87 and for −inf: range
/// reduction x = n ln2 + r, |r| ≤ ln2 / 2, and the degree-6 Taylor polynomial (relative error
/// about 1e-7), eight lanes at a time.
TRAJCAT_INLINE f8 exp_nonpositive(f8 x) {
  const f8 lowest = f8{} - 87.0f;
  const f8 c = x < lowest ? lowest : x;
  const f8 y = c * 1.44269504f + 0.5f;
  i8 n = __builtin_convertvector(y, i8);    // toward zero; floor for the negative y:
  n += __builtin_convertvector(n, f8) > y;  // −1 where truncation rounded up
  const f8 nf = __builtin_convertvector(n, f8);
  const f8 r = c - nf * 0.693145752f - nf * 1.42860677e-6f;
  f8 p = f8{} + 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const i8 bits = (n + 127) << 23;
  f8 two_n;
  std::memcpy(&two_n, &bits, sizeof two_n);
  return x < lowest ? f8{} : p * two_n;
}

/// row[0..L) = softmax(scores[0..L)); scores [Lp] is scratch (its tail is overwritten).
TRAJCAT_INLINE void softmax_row(float* __restrict__ scores, float* __restrict__ row, int64_t L) {
  const int64_t Lp = padded(L);
  float top = -std::numeric_limits<float>::infinity();
  for (int64_t j = 0; j < L; ++j) top = std::max(top, scores[j]);
  for (int64_t j = L; j < Lp; ++j) scores[j] = -std::numeric_limits<float>::infinity();
  const f8 shift = f8{} + top;
  for (int64_t j = 0; j < Lp; j += 8)
    store8(scores + j, exp_nonpositive(load8(scores + j) - shift));
  float sum = 0.0f;
  for (int64_t j = 0; j < L; ++j) sum += scores[j];
  const float inv = 1.0f / sum;
  for (int64_t j = 0; j < L; ++j) row[j] = scores[j] * inv;
}

/// p = softmax(scale · q kᵀ + bias) row by row, y = p v.
/// Scratch: kt [h, Lkp], qs [h], scores [Lkp] (the padded width keeps every lane in a register
/// block; Lkp = padded(Lk)).
TRAJCAT_INLINE void forward_body(const Matrix& m, float* __restrict__ y, float* __restrict__ kt,
                                 float* __restrict__ qs, float* __restrict__ scores) {
  const int64_t Lq = m.Lq, Lk = m.Lk, h = m.h, Lkp = padded(Lk);
  transpose_padded(m.k, kt, Lk, h);
  for (int64_t i = 0; i < Lq; ++i) {
    for (int64_t c = 0; c < h; ++c) qs[c] = m.q[i * h + c] * m.scale;
    weighted_rows(qs, 1, kt, Lkp, h, scores, Lkp, /*accumulate=*/false);
    if (m.bias != nullptr) {
      for (int64_t j = 0; j < Lk; ++j) scores[j] += m.bias[i * Lk + j];
    }
    float* __restrict__ row = m.p + i * Lk;
    softmax_row(scores, row, Lk);
    weighted_rows(row, 1, m.v, h, Lk, y + i * h, h, /*accumulate=*/false);
  }
}

/// Gradients of forward_body: dq [Lq, h], dk, dv [Lk, h] (overwritten) from dy [Lq, h].
/// Scratch: vt [h, Lkp], ds [Lq, Lk], dp [Lkp].
TRAJCAT_INLINE void backward_body(const Matrix& m, const float* __restrict__ dy,
                                  float* __restrict__ dq, float* __restrict__ dk,
                                  float* __restrict__ dv, float* __restrict__ vt,
                                  float* __restrict__ ds, float* __restrict__ dp) {
  const int64_t Lq = m.Lq, Lk = m.Lk, h = m.h, Lkp = padded(Lk);
  transpose_padded(m.v, vt, Lk, h);
  for (int64_t i = 0; i < Lq; ++i) {
    const float* __restrict__ row = m.p + i * Lk;
    float* __restrict__ dsi = ds + i * Lk;
    // dP row = dy_i vᵀ, then the softmax backward, with the score scale folded in.
    weighted_rows(dy + i * h, 1, vt, Lkp, h, dp, Lkp, /*accumulate=*/false);
    float dot = 0.0f;
    for (int64_t j = 0; j < Lk; ++j) dot += row[j] * dp[j];
    for (int64_t j = 0; j < Lk; ++j) dsi[j] = row[j] * (dp[j] - dot) * m.scale;
    weighted_rows(dsi, 1, m.k, h, Lk, dq + i * h, h, /*accumulate=*/false);  // dq = dS k
  }
  for (int64_t j = 0; j < Lk; ++j) {
    weighted_rows(ds + j, Lk, m.q, h, Lq, dk + j * h, h, /*accumulate=*/false);  // dk = dSᵀ q
    weighted_rows(m.p + j, Lk, dy, h, Lq, dv + j * h, h, /*accumulate=*/false);  // dv = Pᵀ dy
  }
}

#if TRAJCAT_X86_DISPATCH
__attribute__((target("avx2,fma"))) void forward_avx2(const Matrix& m, float* y, float* kt,
                                                      float* qs, float* scores) {
  forward_body(m, y, kt, qs, scores);
}
__attribute__((target("avx2,fma"))) void backward_avx2(const Matrix& m, const float* dy, float* dq,
                                                       float* dk, float* dv, float* vt, float* ds,
                                                       float* dp) {
  backward_body(m, dy, dq, dk, dv, vt, ds, dp);
}
using simd::cpu_has_avx2_fma;
#endif

void forward_matrix(const Matrix& m, float* y, float* kt, float* qs, float* scores) {
#if TRAJCAT_X86_DISPATCH
  if (cpu_has_avx2_fma()) return forward_avx2(m, y, kt, qs, scores);
#endif
  forward_body(m, y, kt, qs, scores);
}

void backward_matrix(const Matrix& m, const float* dy, float* dq, float* dk, float* dv, float* vt,
                     float* ds, float* dp) {
#if TRAJCAT_X86_DISPATCH
  if (cpu_has_avx2_fma()) return backward_avx2(m, dy, dq, dk, dv, vt, ds, dp);
#endif
  backward_body(m, dy, dq, dk, dv, vt, ds, dp);
}

/// Contiguous float32 views of the inputs and the bias's per-matrix stride (0: shared).
struct Inputs {
  at::Tensor q, k, v, bias;
  int64_t M = 0, Lq = 0, Lk = 0, h = 0, bias_stride = 0;
};

Inputs prepare(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
               const at::Tensor& bias) {
  TRAJCAT_CHECK(fused_attention_applies(q, k) && k.dim() == 3 && k.size(0) == q.size(0) &&
                    k.size(2) == q.size(2) && v.sizes() == k.sizes() &&
                    k.scalar_type() == at::kFloat && v.scalar_type() == at::kFloat && k.is_cpu() &&
                    v.is_cpu(),
                "fused attention: q must be float32 CPU [M, Lq ≤ {0}, h] and k, v [M, Lk ≤ {0}, "
                "h] of one shape, got {1}, {2}, {3}",
                kMaxFusedAttentionLength, shape_of(q), shape_of(k), shape_of(v));
  Inputs in{q.contiguous(), k.contiguous(), v.contiguous(),
            at::Tensor(),   q.size(0),      q.size(1),
            k.size(1),      q.size(2),      0};
  if (bias.defined() && bias.numel() > 0) {  // [0]: no bias (FusedAttentionFunction)
    TRAJCAT_CHECK(bias.dim() == 3 && bias.size(1) == in.Lq && bias.size(2) == in.Lk &&
                      (bias.size(0) == 1 || bias.size(0) == in.M) &&
                      bias.scalar_type() == at::kFloat && bias.is_cpu(),
                  "fused attention: bias must be float32 [1 or {}, {}, {}], got {}", in.M, in.Lq,
                  in.Lk, shape_of(bias));
    in.bias = bias.contiguous();
    in.bias_stride = bias.size(0) == 1 ? 0 : in.Lq * in.Lk;
  }
  return in;
}

/// Matrices per parallel task: about 100k multiply-adds each, so batch-1 calls stay inline.
int64_t grain_size(const Inputs& in) {
  return std::max<int64_t>(1, 100000 / std::max<int64_t>(1, in.Lq * in.Lk * in.h));
}

Matrix matrix_at(const Inputs& in, const at::Tensor& p, int64_t m, float scale) {
  return {in.q.data_ptr<float>() + m * in.Lq * in.h,
          in.k.data_ptr<float>() + m * in.Lk * in.h,
          in.v.data_ptr<float>() + m * in.Lk * in.h,
          in.bias.defined() ? in.bias.data_ptr<float>() + m * in.bias_stride : nullptr,
          p.data_ptr<float>() + m * in.Lq * in.Lk,
          in.Lq,
          in.Lk,
          in.h,
          scale};
}

/// Runs the forward kernel; returns y [M, Lq, h] and fills p [M, Lq, Lk].
at::Tensor run_forward(const Inputs& in, const at::Tensor& p, float scale) {
  at::Tensor y = at::empty({in.M, in.Lq, in.h}, in.q.options());
  float* y_data = y.data_ptr<float>();
  at::parallel_for(0, in.M, grain_size(in), [&](int64_t begin, int64_t end) {
    const size_t Lkp = static_cast<size_t>(padded(in.Lk)), h = static_cast<size_t>(in.h);
    std::vector<float> kt(Lkp * h), qs(h), scores(Lkp);
    for (int64_t m = begin; m < end; ++m) {
      forward_matrix(matrix_at(in, p, m, scale), y_data + m * in.Lq * in.h, kt.data(), qs.data(),
                     scores.data());
    }
  });
  return y;
}

class FusedAttentionFunction : public torch::autograd::Function<FusedAttentionFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& q,
                            const at::Tensor& k, const at::Tensor& v, const at::Tensor& bias,
                            double scale) {
    Inputs in = prepare(q, k, v, bias);
    at::Tensor p = at::empty({in.M, in.Lq, in.Lk}, in.q.options());
    at::Tensor y = run_forward(in, p, static_cast<float>(scale));
    ctx->save_for_backward({in.q, in.k, in.v, p});
    ctx->saved_data["scale"] = scale;
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    Inputs in = prepare(saved[0], saved[1], saved[2], at::Tensor());
    const at::Tensor& p = saved[3];
    const float scale = static_cast<float>(ctx->saved_data["scale"].toDouble());
    at::Tensor dy = grads[0].contiguous();
    at::Tensor dq = at::empty_like(in.q), dk = at::empty_like(in.k), dv = at::empty_like(in.v);
    const int64_t qh = in.Lq * in.h, kh = in.Lk * in.h;
    at::parallel_for(0, in.M, grain_size(in), [&](int64_t begin, int64_t end) {
      const size_t Lkp = static_cast<size_t>(padded(in.Lk));
      std::vector<float> vt(Lkp * static_cast<size_t>(in.h)),
          ds(static_cast<size_t>(in.Lq * in.Lk)), dp(Lkp);
      for (int64_t m = begin; m < end; ++m) {
        backward_matrix(matrix_at(in, p, m, scale), dy.data_ptr<float>() + m * qh,
                        dq.data_ptr<float>() + m * qh, dk.data_ptr<float>() + m * kh,
                        dv.data_ptr<float>() + m * kh, vt.data(), ds.data(), dp.data());
      }
    });
    return {dq, dk, dv, at::Tensor(), at::Tensor()};
  }
};

bool fused_attention_enabled() {
  static const bool enabled = !switched_off("TRAJCAT_UNFUSED_ATTENTION");
  return enabled;
}

}  // namespace

bool fused_attention_applies(const at::Tensor& q, const at::Tensor& k) {
  const auto fits = [](const at::Tensor& x) {
    return x.defined() && x.dim() == 3 && x.is_cpu() && x.scalar_type() == at::kFloat &&
           x.size(1) >= 1 && x.size(1) <= kMaxFusedAttentionLength && x.size(2) >= 1;
  };
  return fused_attention_enabled() && fits(q) && fits(k);
}

at::Tensor fused_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                           const at::Tensor& bias, double scale) {
  const bool differentiable =
      at::GradMode::is_enabled() && (q.requires_grad() || k.requires_grad() || v.requires_grad());
  // An undefined tensor cannot be an autograd function's input: no bias travels as [0].
  if (differentiable) {
    return FusedAttentionFunction::apply(q, k, v, bias.defined() ? bias : at::empty({0}), scale);
  }
  Inputs in = prepare(q, k, v, bias);
  at::Tensor p = at::empty({in.M, in.Lq, in.Lk}, in.q.options());
  return run_forward(in, p, static_cast<float>(scale));
}

}  // namespace trajcat::nn
