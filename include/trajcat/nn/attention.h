#pragma once
/// Multi-head self-attention with a boolean attention mask and optional F-RoPE on queries and
/// keys: softmax(rot(q) · rot(k)ᵀ / sqrt(h) + mask) v, h = d_model / heads.

#include <cstdint>

#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "trajcat/nn/rotary.h"

namespace trajcat::nn {

struct MultiHeadAttentionOptions {
  MultiHeadAttentionOptions(int64_t d_model, int64_t heads) : d_model_(d_model), heads_(heads) {}
  TORCH_ARG(int64_t, d_model);  ///< model width, divisible by heads
  TORCH_ARG(int64_t, heads);    ///< number of heads; head dim must be even when rotary is used
};

/// What every layer of one forward pass shares, prepared once by attention_context: the mask
/// as an additive bias and the rotary cos/sin table.
struct AttentionContext {
  at::Tensor bias;  ///< float [B·heads or 1, L, L]: 0 = may attend, −inf = masked; undefined = full
  RotaryTable rotary;  ///< undefined = no rotary
  int64_t batch = 0;
  int64_t length = 0;
  int64_t heads = 0;
};

/// Validates mask and rotary as MultiHeadAttention::forward documents them and prepares them
/// for x [batch, length, d_model] with `heads` heads of head_dim = d_model / heads, in `dtype`.
/// Throws trajcat::Error on any shape or dtype mismatch.
AttentionContext attention_context(const at::Tensor& mask, const RotaryPositions& rotary,
                                   int64_t batch, int64_t length, int64_t heads, int64_t head_dim,
                                   at::ScalarType dtype);

class MultiHeadAttentionImpl : public torch::nn::Module {
 public:
  explicit MultiHeadAttentionImpl(const MultiHeadAttentionOptions& options);

  /// x [B, L, d_model] → [B, L, d_model].
  /// mask: bool [B or 1, L, L], mask[b, i, j] = true when query i may attend to key j;
  ///   undefined = full attention. Every query row must allow at least one key (a fully masked
  ///   row has no defined softmax and gives NaN).
  /// rotary: when defined, F-RoPE rotates the queries and keys of the active tokens
  ///   (seconds [B or 1, L]); inactive tokens (e.g. registers) are left unrotated.
  /// Throws trajcat::Error on any shape or dtype mismatch.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask = {},
                        const RotaryPositions& rotary = {});

  /// The same with a context from attention_context (for this x's batch, length and heads).
  torch::Tensor forward_with(const torch::Tensor& x, const AttentionContext& context);

  /// Rows [start, start + count) of forward_with(x, context), [B, count, d_model], computed
  /// without the other rows' queries, scores and output projection (every token still serves
  /// as key and value). Throws trajcat::Error when the rows are not inside x's L tokens.
  torch::Tensor forward_rows_with(const torch::Tensor& x, const AttentionContext& context,
                                  int64_t start, int64_t count);

  const MultiHeadAttentionOptions& options() const { return options_; }

 private:
  /// Throws trajcat::Error unless x is [B, L, d_model] and context was prepared for it.
  void check_prepared(const torch::Tensor& x, const AttentionContext& context) const;

  MultiHeadAttentionOptions options_;
  torch::nn::Linear qkv_{nullptr};
  torch::nn::Linear out_{nullptr};
};
TORCH_MODULE(MultiHeadAttention);

}  // namespace trajcat::nn
