#include "trajcat/nn/transformer.h"

#include <string>

#include <ATen/ATen.h>

#include "nn/kernel_switch.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/linear.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

TransformerBlockImpl::TransformerBlockImpl(const TransformerBlockOptions& options)
    : options_(options) {
  const int64_t d = options_.d_model();
  TRAJCAT_CHECK(options_.ffn_mult() >= 1, "transformer block: ffn_mult must be >= 1, got {}",
                options_.ffn_mult());
  attention_norm_ = register_module("attention_norm", RMSNorm(d));
  attention_ = register_module("attention",
                               MultiHeadAttention(MultiHeadAttentionOptions(d, options_.heads())));
  ffn_norm_ = register_module("ffn_norm", RMSNorm(d));
  ffn_in_ = register_module("ffn_in", torch::nn::Linear(d, options_.ffn_mult() * d));
  ffn_out_ = register_module("ffn_out", torch::nn::Linear(options_.ffn_mult() * d, d));
}

torch::Tensor TransformerBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& mask,
                                            const RotaryPositions& rotary) {
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == options_.d_model(),
                "transformer block: x must be [B, L, {}], got {}", options_.d_model(), shape_of(x));
  const int64_t heads = options_.heads();
  return forward_with(x, attention_context(mask, rotary, x.size(0), x.size(1), heads,
                                           options_.d_model() / heads, x.scalar_type()));
}

torch::Tensor TransformerBlockImpl::forward_with(const torch::Tensor& x,
                                                 const AttentionContext& context) {
  at::Tensor y = x + attention_->forward_with(attention_norm_(x), context);
  return y + nn::linear(ffn_out_, at::gelu(nn::linear(ffn_in_, ffn_norm_(y))));
}

torch::Tensor TransformerBlockImpl::forward_rows_with(const torch::Tensor& x,
                                                      const AttentionContext& context,
                                                      int64_t start, int64_t count) {
  at::Tensor y = x.narrow(1, start, count) +
                 attention_->forward_rows_with(attention_norm_(x), context, start, count);
  return y + nn::linear(ffn_out_, at::gelu(nn::linear(ffn_in_, ffn_norm_(y))));
}

TransformerImpl::TransformerImpl(const TransformerOptions& options) : options_(options) {
  TRAJCAT_CHECK(options_.layers() >= 1, "transformer: layers must be >= 1, got {}",
                options_.layers());
  for (int64_t i = 0; i < options_.layers(); ++i) {
    blocks_.push_back(register_module(
        "block" + std::to_string(i),
        TransformerBlock(TransformerBlockOptions(options_.d_model(), options_.heads())
                             .ffn_mult(options_.ffn_mult()))));
  }
}

torch::Tensor TransformerImpl::forward(torch::Tensor x, const torch::Tensor& mask,
                                       const RotaryPositions& rotary) {
  const int64_t d = options_.d_model();
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == d, "transformer: x must be [B, L, {}], got {}", d,
                shape_of(x));
  const int64_t heads = options_.heads();
  const AttentionContext context =
      attention_context(mask, rotary, x.size(0), x.size(1), heads, d / heads, x.scalar_type());
  for (TransformerBlock& block : blocks_) x = block->forward_with(x, context);
  return x;
}

torch::Tensor TransformerImpl::forward_rows(torch::Tensor x, int64_t start, int64_t count,
                                            const torch::Tensor& mask,
                                            const RotaryPositions& rotary) {
  const int64_t d = options_.d_model();
  TRAJCAT_CHECK(x.dim() == 3 && x.size(2) == d, "transformer: x must be [B, L, {}], got {}", d,
                shape_of(x));
  TRAJCAT_CHECK(start >= 0 && count >= 1 && start + count <= x.size(1),
                "transformer: output rows [{}, {}) are not inside the {} tokens", start,
                start + count, x.size(1));
  static const bool full_last_block = switched_off("TRAJCAT_FULL_LAST_LAYER");  // A/B switch
  if (full_last_block) return forward(x, mask, rotary).narrow(1, start, count);
  const int64_t heads = options_.heads();
  const AttentionContext context =
      attention_context(mask, rotary, x.size(0), x.size(1), heads, d / heads, x.scalar_type());
  const size_t last = blocks_.size() - 1;
  for (size_t i = 0; i < last; ++i) x = blocks_[i]->forward_with(x, context);
  return blocks_[last]->forward_rows_with(x, context, start, count);
}

}  // namespace trajcat::nn
