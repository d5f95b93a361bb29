#pragma once
/// What trajcat's hand-vectorized CPU kernels share (private to trajcat_nn: fused attention,
/// the few-row inference product): eight floats as one GCC vector (one AVX register; two SSE
/// registers in the baseline build), unaligned loads and stores through memcpy, and the switch
/// between the kernels' AVX2 + FMA and baseline builds. The kernels are compiled twice, and the
/// first call picks by what the CPU supports (__builtin_cpu_supports; GCC's target_clones
/// "arch=" would test the CPU model, not its features). Nothing depends on -ffast-math.
#include <cstdint>
#include <cstring>

#if defined(__GNUC__) && defined(__x86_64__)
#define TRAJCAT_X86_DISPATCH 1
#define TRAJCAT_INLINE inline __attribute__((always_inline))
#else
#define TRAJCAT_X86_DISPATCH 0
#define TRAJCAT_INLINE inline
#endif

// The helpers are always inlined, so their vector arguments never cross a call boundary.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace trajcat::nn::simd {

typedef float f8 __attribute__((vector_size(32)));
typedef int32_t i8 __attribute__((vector_size(32)));

TRAJCAT_INLINE f8 load8(const float* p) {
  f8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

TRAJCAT_INLINE void store8(float* p, f8 v) { std::memcpy(p, &v, sizeof v); }

#if TRAJCAT_X86_DISPATCH
/// Whether the CPU runs the AVX2 + FMA builds (checked once).
inline bool cpu_has_avx2_fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}
#endif

}  // namespace trajcat::nn::simd
