#pragma once
/// fp32 matrix products through oneDNN's GEMM (dnnl_sgemm), for nn::linear on the CPU.
///
/// Why: libtorch 1.13's CPU addmm/mm call OpenBLAS, and Debian 12's OpenBLAS 0.3.21 runs this
/// project's Zen 5 machine with its Haswell (AVX2) kernels (it does not know the CPU; this
/// environment also pins OPENBLAS_CORETYPE=Haswell because newer kernel choices of that build
/// compute wrong results on some processors). oneDNN, which libtorch links already (Debian's
/// libdnnl2), picks its kernels from the CPU's features at run time (AVX-512 here) and runs the
/// training products 1.5-2x faster on 2 threads (docs/performance.md). Threads: oneDNN's OpenMP
/// build uses omp_get_max_threads(), which at::set_num_threads sets.
///
/// Built only when CMake finds oneDNN (TRAJCAT_WITH_ONEDNN); otherwise onednn_gemm_applies is
/// always false and nn::linear uses at::linear. TRAJCAT_BLAS_LINEAR=1 turns it off (A/B
/// switch, escape hatch).

#include <ATen/core/Tensor.h>

namespace trajcat::nn {

/// Whether onednn_linear takes these operands: float32 CPU tensors, x [..., in] with at least
/// one row, weight [out, in], bias undefined or [out]; oneDNN built in and not switched off.
bool onednn_gemm_applies(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

/// x [..., in] · weightᵀ + bias → [..., out], differentiable in x, weight and bias (the
/// backward's products go through oneDNN as well; a backward that builds a graph, for higher
/// derivatives, uses libtorch's ops). Throws trajcat::Error on operands it does not take.
at::Tensor onednn_linear(const at::Tensor& x, const at::Tensor& weight, const at::Tensor& bias);

}  // namespace trajcat::nn
