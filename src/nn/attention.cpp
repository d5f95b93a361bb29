#include "trajcat/nn/attention.h"

#include <cmath>
#include <limits>

#include <ATen/ATen.h>

#include "nn/fused_attention.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/linear.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

AttentionContext attention_context(const at::Tensor& mask, const RotaryPositions& rotary,
                                   int64_t batch, int64_t length, int64_t heads, int64_t head_dim,
                                   at::ScalarType dtype) {
  const int64_t B = batch;
  const int64_t L = length;
  AttentionContext context;
  context.batch = B;
  context.length = L;
  context.heads = heads;
  if (rotary.defined()) {
    TRAJCAT_CHECK(rotary.seconds.dim() == 2 && rotary.seconds.size(1) == L &&
                      (rotary.seconds.size(0) == 1 || rotary.seconds.size(0) == B),
                  "attention: rotary positions must be [{} or 1, {}], got {}", B, L,
                  shape_of(rotary.seconds));
    if (rotary.table.defined()) {
      TRAJCAT_CHECK(rotary.table.cos.dim() == 4 && rotary.table.cos.size(2) == L &&
                        rotary.table.cos.size(3) == head_dim / 2 &&
                        rotary.table.cos.scalar_type() == dtype,
                    "attention: precomputed rotary table {} does not fit length {} and head dim {}",
                    shape_of(rotary.table.cos), L, head_dim);
      context.rotary = rotary.table;
    } else {
      context.rotary = rotary_table(rotary, head_dim, dtype);
    }
  }
  if (mask.defined()) {
    TRAJCAT_CHECK(mask.dim() == 3 && mask.scalar_type() == at::kBool && mask.size(1) == L &&
                      mask.size(2) == L && (mask.size(0) == 1 || mask.size(0) == B),
                  "attention: mask must be bool [{} or 1, {}, {}], got {} ({})", B, L, L,
                  shape_of(mask), c10::toString(mask.scalar_type()));
    at::Tensor bias =
        at::zeros(mask.sizes(), mask.options().dtype(dtype))
            .masked_fill_(mask.logical_not(), -std::numeric_limits<double>::infinity());
    // One row per (chunk, head), as the batched matrix products see them.
    if (bias.size(0) == B && B > 1) {
      bias = bias.unsqueeze(1).expand({B, heads, L, L}).reshape({B * heads, L, L});
    }
    context.bias = bias;
  }
  return context;
}

namespace {

/// softmax(scale · q kᵀ + bias) v with libtorch's batched products (GPU, float64, long L).
at::Tensor unfused_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                             const at::Tensor& bias, double scale) {
  // bmm, then scale and bias in place (bmm's backward needs its inputs, not its output).
  // Not baddbmm: libtorch 1.13's CPU baddbmm loops over the B·heads matrices through the
  // dispatcher (one addmm_ each), several times slower than bmm's direct loop.
  at::Tensor scores = at::bmm(q, k.transpose(1, 2)).mul_(scale);
  if (bias.defined()) scores.add_(bias);
  return at::bmm(at::softmax(scores, -1), v);  // [M, L, h]
}

/// softmax(q kᵀ / √h + bias) v for q [B·heads, rows, h] and k, v [B·heads, L, h] (the fused
/// kernel where it applies), then the output projection: [B, rows, d_model].
at::Tensor attend_and_project(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                              const at::Tensor& bias, const torch::nn::Linear& out, int64_t B) {
  const int64_t rows = q.size(1), h = q.size(2), heads = q.size(0) / B;
  const double scale = 1.0 / std::sqrt(static_cast<double>(h));
  at::Tensor y = fused_attention_applies(q, k) ? fused_attention(q, k, v, bias, scale)
                                               : unfused_attention(q, k, v, bias, scale);
  return nn::linear(out, y.view({B, heads, rows, h}).transpose(1, 2).reshape({B, rows, heads * h}));
}

}  // namespace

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
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == d, "attention: x must be [B, L, {}], got {}", d,
                shape_of(x));
  const int64_t heads = options_.heads();
  return forward_with(
      x, attention_context(mask, rotary, x.size(0), x.size(1), heads, d / heads, x.scalar_type()));
}

void MultiHeadAttentionImpl::check_prepared(const torch::Tensor& x,
                                            const AttentionContext& context) const {
  const int64_t d = options_.d_model();
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == d, "attention: x must be [B, L, {}], got {}", d,
                shape_of(x));
  TRAJCAT_CHECK(context.batch == x.size(0) && context.length == x.size(1) &&
                    context.heads == options_.heads(),
                "attention: context prepared for [{}, {}] with {} heads, x is {} with {} heads",
                context.batch, context.length, context.heads, shape_of(x), options_.heads());
}

torch::Tensor MultiHeadAttentionImpl::forward_with(const torch::Tensor& x,
                                                   const AttentionContext& context) {
  check_prepared(x, context);
  const int64_t d = options_.d_model();
  const int64_t heads = options_.heads();
  const int64_t B = x.size(0);
  const int64_t L = x.size(1);
  const int64_t h = d / heads;

  // [B, L, 3d] → [3, B, heads, L, h]; queries and keys are rotated together in one pass.
  at::Tensor qkv = nn::linear(qkv_, x).view({B, L, 3, heads, h}).permute({2, 0, 3, 1, 4});
  at::Tensor qk = qkv.narrow(0, 0, 2);
  if (context.rotary.defined()) qk = apply_rotation(qk, context.rotary);
  // Batched products over B·heads matrices of [L, h].
  at::Tensor q = qk.select(0, 0).reshape({B * heads, L, h});
  at::Tensor k = qk.select(0, 1).reshape({B * heads, L, h});
  at::Tensor v = qkv.select(0, 2).reshape({B * heads, L, h});
  return attend_and_project(q, k, v, context.bias, out_, B);
}

torch::Tensor MultiHeadAttentionImpl::forward_rows_with(const torch::Tensor& x,
                                                        const AttentionContext& context,
                                                        int64_t start, int64_t count) {
  check_prepared(x, context);
  const int64_t d = options_.d_model();
  const int64_t heads = options_.heads();
  const int64_t B = x.size(0);
  const int64_t L = x.size(1);
  const int64_t h = d / heads;
  TRAJCAT_CHECK(start >= 0 && count >= 1 && start + count <= L,
                "attention: output rows [{}, {}) are not inside the {} tokens", start,
                start + count, L);
  if (start == 0 && count == L) return forward_with(x, context);

  // Keys and values of every token, queries of the wanted rows only: the rows of qkv's weight.
  const at::Tensor& w = qkv_->weight;
  const at::Tensor& b = qkv_->bias;
  at::Tensor rows = x.narrow(1, start, count).contiguous();
  const auto bias_rows = [&](int64_t first, int64_t n) {
    return b.defined() ? b.narrow(0, first, n) : at::Tensor();
  };
  at::Tensor q = nn::linear(rows, w.narrow(0, 0, d), bias_rows(0, d))
                     .view({B, count, heads, h})
                     .transpose(1, 2);  // [B, heads, count, h]
  at::Tensor kv = nn::linear(x, w.narrow(0, d, 2 * d), bias_rows(d, 2 * d))
                      .view({B, L, 2, heads, h})
                      .permute({2, 0, 3, 1, 4});  // [2, B, heads, L, h]
  at::Tensor k = kv.select(0, 0);
  if (context.rotary.defined()) {
    const RotaryTable& t = context.rotary;
    q = apply_rotation(q, RotaryTable{t.cos.narrow(2, start, count).contiguous(),
                                      t.sin.narrow(2, start, count).contiguous()});
    k = apply_rotation(k, t);
  }
  at::Tensor q3 = q.reshape({B * heads, count, h});
  at::Tensor k3 = k.reshape({B * heads, L, h});
  at::Tensor v3 = kv.select(0, 1).reshape({B * heads, L, h});
  at::Tensor bias = context.bias.defined() ? context.bias.narrow(1, start, count) : at::Tensor();
  return attend_and_project(q3, k3, v3, bias, out_, B);
}

}  // namespace trajcat::nn
