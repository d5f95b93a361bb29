#pragma once
/// The environment switches that turn trajcat's fused CPU kernels off (private to trajcat_nn):
/// TRAJCAT_UNFUSED_ATTENTION, TRAJCAT_UNFUSED_RMS_NORM, TRAJCAT_UNFUSED_ROTARY,
/// TRAJCAT_UNFUSED_LINEAR (inference products on few rows, nn/small_gemm.h),
/// TRAJCAT_NO_AVX512 (that product's AVX2 kernel where the CPU has AVX-512),
/// TRAJCAT_BLAS_LINEAR (nn::linear through libtorch's BLAS instead of oneDNN,
/// nn/onednn_gemm.h) and TRAJCAT_FULL_LAST_LAYER (Transformer::forward_rows computes every
/// row), for A/B timing and as an escape hatch. Read once per variable; "1" turns it off.
#include <cstdlib>
#include <cstring>

namespace trajcat::nn {

/// Whether the environment variable `name` is "1".
inline bool switched_off(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && std::strcmp(value, "1") == 0;
}

}  // namespace trajcat::nn
