#include "trajcat/nn/attention.h"

#include <cmath>
#include <limits>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

MultiHeadAttentionImpl::MultiHeadAttentionImpl(const MultiHeadAttentionOptions& options)
    : options_(options) {
  const int64_t d = options_.d_model();
  TRAJCAT_CHECK(d >= 1 && options_.heads() >= 1 && d % options_.heads() == 0,
                "attention: d_model must be a positive multiple of heads, got d_model {} and "
                "heads {}",
                d, options_.heads());
  qkv_ = register_module("qkv", torch::nn::Linear(d, 3 * d));
  out_ = register_module("out", torch::nn::Linear(d, d));
}

torch::Tensor MultiHeadAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& mask,
                                              const RotaryPositions& rotary) {
  const int64_t d = options_.d_model();
  const int64_t heads = options_.heads();
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == d, "attention: x must be [B, L, {}], got {}", d,
                shape_of(x));
  const int64_t B = x.size(0);
  const int64_t L = x.size(1);
  const int64_t h = d / heads;

  // [B, L, 3d] → 3 × [B, heads, L, h]
  std::vector<at::Tensor> qkv =
      qkv_(x).view({B, L, 3, heads, h}).permute({2, 0, 3, 1, 4}).unbind(0);
  at::Tensor q = qkv[0];
  at::Tensor k = qkv[1];
  at::Tensor v = qkv[2];
  if (rotary.defined()) {
    TRAJCAT_CHECK(rotary.seconds.dim() == 2 && rotary.seconds.size(1) == L &&
                      (rotary.seconds.size(0) == 1 || rotary.seconds.size(0) == B),
                  "attention: rotary positions must be [{} or 1, {}], got {}", B, L,
                  shape_of(rotary.seconds));
    at::Tensor angles = frope_angles(rotary, h, q.scalar_type());
    q = apply_rotation(q, angles);
    k = apply_rotation(k, angles);
  }
  at::Tensor scores = at::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(h));
  if (mask.defined()) {
    TRAJCAT_CHECK(mask.dim() == 3 && mask.scalar_type() == at::kBool && mask.size(1) == L &&
                      mask.size(2) == L && (mask.size(0) == 1 || mask.size(0) == B),
                  "attention: mask must be bool [{} or 1, {}, {}], got {} ({})", B, L, L,
                  shape_of(mask), c10::toString(mask.scalar_type()));
    scores = scores.masked_fill(mask.logical_not().unsqueeze(1),
                                -std::numeric_limits<double>::infinity());
  }
  at::Tensor y = at::matmul(at::softmax(scores, -1), v);  // [B, heads, L, h]
  return out_(y.transpose(1, 2).reshape({B, L, d}));
}

}  // namespace trajcat::nn
