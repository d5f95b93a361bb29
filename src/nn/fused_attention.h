#pragma once
/// Scaled dot-product attention over many short sequences in one pass per sequence, for the CPU.
///
/// libtorch 1.13's CPU bmm runs [M, L, h] products as one GEMM call per matrix, serially (three
/// `select`s and an OpenBLAS call for each of the B·heads matrices), so for CAT's short windows
/// (L = K + N ≈ 20–70) attention costs far more than its arithmetic, and a second thread makes it
/// slower. This kernel computes softmax(scale · q kᵀ + bias) v and its gradients matrix by
/// matrix, in parallel over the matrices (at::parallel_for), with AVX2/FMA and baseline versions
/// chosen at load time. Measured in docs/performance.md.

#include <ATen/ATen.h>

namespace trajcat::nn {

/// Longest sequence the fused kernel takes; longer ones use libtorch's bmm.
constexpr int64_t kMaxFusedAttentionLength = 256;

/// Whether fused_attention takes q and k: float32 on the CPU, 3-D, lengths ≤
/// kMaxFusedAttentionLength, and the environment variable TRAJCAT_UNFUSED_ATTENTION is not set
/// to 1 (an escape hatch and an A/B switch for benchmarks, read once).
bool fused_attention_applies(const at::Tensor& q, const at::Tensor& k);

/// y = softmax(scale · q kᵀ + bias) v.
///   q:       [M, Lq, h] float32 CPU tensor (any strides): the query rows wanted;
///   k, v:    [M, Lk, h], the keys and values (Lq = Lk for self-attention over all rows; fewer
///            query rows when only some outputs are needed, e.g. a transformer's last layer);
///   bias:    undefined or additive [1 or M, Lq, Lk] float32 (−inf masks a key); not
///            differentiated.
/// Returns y [M, Lq, h]. Differentiable in q, k and v when grad mode is on and one of them
/// requires grad (a custom autograd function that keeps the softmax probabilities, [M, Lq, Lk]).
/// Throws trajcat::Error on shapes or dtypes it does not take (check fused_attention_applies).
at::Tensor fused_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                           const at::Tensor& bias, double scale);

}  // namespace trajcat::nn
