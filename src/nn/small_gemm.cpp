#include "nn/small_gemm.h"

#include <algorithm>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "nn/kernel_switch.h"
#include "nn/vector8.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {
namespace {

using simd::f8;
using simd::load8;

TRAJCAT_INLINE float sum8(f8 v) {
  return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7]));
}

/// The operands of one product: x [rows, in], w [out, in], bias [out] or null, y [rows, out].
struct Operands {
  const float* x;
  const float* w;
  const float* bias;
  float* y;
  int64_t rows, in, out;
};

/// y[m, n] for m in [m0, m0 + MR), n in [n0, n0 + NR): MR × NR dot products over `in`.
template <int MR, int NR>
TRAJCAT_INLINE void dot_block(const Operands& o, int64_t m0, int64_t n0) {
  const int64_t in = o.in, vec_end = in / 8 * 8;
  f8 acc[MR][NR] = {};
  for (int64_t k = 0; k < vec_end; k += 8) {
    f8 xv[MR], wv[NR];
    for (int i = 0; i < MR; ++i) xv[i] = load8(o.x + (m0 + i) * in + k);
    for (int j = 0; j < NR; ++j) wv[j] = load8(o.w + (n0 + j) * in + k);
    for (int i = 0; i < MR; ++i) {
      for (int j = 0; j < NR; ++j) acc[i][j] += xv[i] * wv[j];
    }
  }
  for (int i = 0; i < MR; ++i) {
    for (int j = 0; j < NR; ++j) {
      float s = sum8(acc[i][j]);
      for (int64_t k = vec_end; k < in; ++k) s += o.x[(m0 + i) * in + k] * o.w[(n0 + j) * in + k];
      o.y[(m0 + i) * o.out + n0 + j] = s + (o.bias != nullptr ? o.bias[n0 + j] : 0.0f);
    }
  }
}

/// Output features [n0, n0 + NR) for every row: blocks of 3 rows of x, then the tail rows.
template <int NR>
TRAJCAT_INLINE void columns(const Operands& o, int64_t n0) {
  int64_t m = 0;
  for (; m + 3 <= o.rows; m += 3) dot_block<3, NR>(o, m, n0);
  for (; m < o.rows; ++m) dot_block<1, NR>(o, m, n0);
}

/// Output features [n_begin, n_end): blocks of 3 weight rows × 3 rows of x (nine accumulators
/// and six operands fill 15 of the 16 vector registers), then the tails.
TRAJCAT_INLINE void product_body(const Operands& o, int64_t n_begin, int64_t n_end) {
  int64_t n = n_begin;
  for (; n + 3 <= n_end; n += 3) columns<3>(o, n);
  for (; n < n_end; ++n) columns<1>(o, n);
}

#if TRAJCAT_X86_DISPATCH
__attribute__((target("avx2,fma"))) void product_avx2(const Operands& o, int64_t n_begin,
                                                      int64_t n_end) {
  product_body(o, n_begin, n_end);
}
using simd::cpu_has_avx2_fma;
#endif

void product(const Operands& o, int64_t n_begin, int64_t n_end) {
#if TRAJCAT_X86_DISPATCH
  if (cpu_has_avx2_fma()) return product_avx2(o, n_begin, n_end);
#endif
  product_body(o, n_begin, n_end);
}

bool cpu_float(const at::Tensor& t) {
  return t.defined() && t.is_cpu() && t.scalar_type() == at::kFloat && t.is_contiguous();
}

}  // namespace

bool small_linear_applies(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias) {
  static const bool enabled = !switched_off("TRAJCAT_UNFUSED_LINEAR");
  if (!enabled || !cpu_float(x) || !cpu_float(weight) || weight.dim() != 2 || x.dim() < 1) {
    return false;
  }
  const int64_t in = weight.size(1);
  if (in < 1 || x.size(-1) != in || x.numel() / in > kSmallGemmMaxRows || x.numel() == 0) {
    return false;
  }
  return !bias.defined() || (cpu_float(bias) && bias.dim() == 1 && bias.size(0) == weight.size(0));
}

at::Tensor small_linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias,
                        int threads) {
  TRAJCAT_CHECK(small_linear_applies(x, weight, bias),
                "small linear: expected contiguous float32 CPU x [<= {} rows, in], weight "
                "[out, in] and bias [out], got {}, {} and {}",
                kSmallGemmMaxRows, shape_of(x), shape_of(weight), shape_of(bias));
  const int64_t in = weight.size(1), out = weight.size(0);
  std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end());
  shape.back() = out;
  at::Tensor y = at::empty(shape, x.options());
  const Operands o{x.data_ptr<float>(),
                   weight.data_ptr<float>(),
                   bias.defined() ? bias.data_ptr<float>() : nullptr,
                   y.data_ptr<float>(),
                   x.numel() / in,
                   in,
                   out};
  // Whole groups of 3 weight rows per thread; at::parallel_for runs one chunk per thread.
  const int64_t groups = (out + 2) / 3;
  const int64_t parts = std::max<int64_t>(1, std::min<int64_t>(threads, groups));
  if (parts == 1) {
    product(o, 0, out);
    return y;
  }
  at::parallel_for(0, parts, 1, [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      const int64_t first = std::min(out, groups * p / parts * 3);
      const int64_t last = std::min(out, groups * (p + 1) / parts * 3);
      product(o, first, last);
    }
  });
  return y;
}

}  // namespace trajcat::nn
