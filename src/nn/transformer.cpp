#include "trajcat/nn/transformer.h"

#include <string>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"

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
  at::Tensor y = x + attention_(attention_norm_(x), mask, rotary);
  return y + ffn_out_(at::gelu(ffn_in_(ffn_norm_(y))));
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
  for (TransformerBlock& block : blocks_) x = block(x, mask, rotary);
  return x;
}

}  // namespace trajcat::nn
