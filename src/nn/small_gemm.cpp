#include "nn/small_gemm.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include "nn/kernel_switch.h"
#include "nn/vector8.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {
namespace {

/// W floats as one GCC vector: 8 (one AVX register) or 16 (one AVX-512 register).
template <int W>
struct Lanes {
  typedef float type __attribute__((vector_size(W * sizeof(float))));
};

template <int W>
TRAJCAT_INLINE typename Lanes<W>::type load(const float* p) {
  typename Lanes<W>::type v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

/// The lanes' sum, halving the vector until 8 lanes are left, then in a fixed tree.
template <int W>
TRAJCAT_INLINE float sum(typename Lanes<W>::type v) {
  if constexpr (W == 16) {
    typename Lanes<8>::type lo, hi;
    std::memcpy(&lo, &v, sizeof lo);
    std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
    return sum<8>(lo + hi);
  } else {
    return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7]));
  }
}

/// The operands of one product: x [rows, in], w [out, in], bias [out] or null, y [rows, out].
struct Operands {
  const float* x;
  const float* w;
  const float* bias;
  float* y;
  int64_t rows, in, out;
};

/// y[m, n] for m in [m0, m0 + MR), n in [n0, n0 + NR): MR × NR dot products over `in`, W lanes
/// at a time.
template <int W, int MR, int NR>
TRAJCAT_INLINE void dot_block(const Operands& o, int64_t m0, int64_t n0) {
  using V = typename Lanes<W>::type;
  const int64_t in = o.in, vec_end = in / W * W;
  V acc[MR][NR] = {};
  for (int64_t k = 0; k < vec_end; k += W) {
    V xv[MR], wv[NR];
    for (int i = 0; i < MR; ++i) xv[i] = load<W>(o.x + (m0 + i) * in + k);
    for (int j = 0; j < NR; ++j) wv[j] = load<W>(o.w + (n0 + j) * in + k);
    for (int i = 0; i < MR; ++i) {
      for (int j = 0; j < NR; ++j) acc[i][j] += xv[i] * wv[j];
    }
  }
  for (int i = 0; i < MR; ++i) {
    for (int j = 0; j < NR; ++j) {
      float s = sum<W>(acc[i][j]);
      for (int64_t k = vec_end; k < in; ++k) s += o.x[(m0 + i) * in + k] * o.w[(n0 + j) * in + k];
      o.y[(m0 + i) * o.out + n0 + j] = s + (o.bias != nullptr ? o.bias[n0 + j] : 0.0f);
    }
  }
}

/// Output features [n0, n0 + NR) for every row: blocks of MR rows of x, then the tail rows.
template <int W, int MR, int NR>
TRAJCAT_INLINE void columns(const Operands& o, int64_t n0) {
  int64_t m = 0;
  for (; m + MR <= o.rows; m += MR) dot_block<W, MR, NR>(o, m, n0);
  for (; m < o.rows; ++m) dot_block<W, 1, NR>(o, m, n0);
}

/// Output features [n_begin, n_end): blocks of NR weight rows × MR rows of x, then the tails.
/// (MR × NR accumulators and MR + NR operands must fit the vector registers: 3 × 3 in the 16 of
/// AVX2, 4 × 4 in the 32 of AVX-512.)
template <int W, int MR, int NR>
TRAJCAT_INLINE void product_body(const Operands& o, int64_t n_begin, int64_t n_end) {
  int64_t n = n_begin;
  for (; n + NR <= n_end; n += NR) columns<W, MR, NR>(o, n);
  for (; n < n_end; ++n) columns<W, MR, 1>(o, n);
}

#if TRAJCAT_X86_DISPATCH
__attribute__((target("avx512f,avx512dq,avx512bw,avx512vl,avx2,fma"))) void product_avx512(
    const Operands& o, int64_t n_begin, int64_t n_end) {
  product_body<16, 4, 4>(o, n_begin, n_end);
}
__attribute__((target("avx2,fma"))) void product_avx2(const Operands& o, int64_t n_begin,
                                                      int64_t n_end) {
  product_body<8, 3, 3>(o, n_begin, n_end);
}
using simd::cpu_has_avx2_fma;

bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  return has;
}
#endif

void product(const Operands& o, int64_t n_begin, int64_t n_end) {
#if TRAJCAT_X86_DISPATCH
  static const bool avx512 = cpu_has_avx512() && !switched_off("TRAJCAT_NO_AVX512");
  if (avx512) return product_avx512(o, n_begin, n_end);
  if (cpu_has_avx2_fma()) return product_avx2(o, n_begin, n_end);
#endif
  product_body<8, 3, 3>(o, n_begin, n_end);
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
  // Whole groups of 12 weight rows per thread (whole blocks of 3 and of 4); at::parallel_for
  // runs one chunk per thread.
  constexpr int64_t kGroup = 12;
  const int64_t groups = (out + kGroup - 1) / kGroup;
  const int64_t parts = std::max<int64_t>(1, std::min<int64_t>(threads, groups));
  if (parts == 1) {
    product(o, 0, out);
    return y;
  }
  at::parallel_for(0, parts, 1, [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      const int64_t first = std::min(out, groups * p / parts * kGroup);
      const int64_t last = std::min(out, groups * (p + 1) / parts * kGroup);
      product(o, first, last);
    }
  });
  return y;
}

}  // namespace trajcat::nn
