#pragma once
/// Pre-norm transformer: each block is
///   x ← x + MHA(RMSNorm(x), mask, rotary);  x ← x + FFN(RMSNorm(x)),
/// FFN = Linear(d, ffn_mult·d) → GELU → Linear(ffn_mult·d, d). A Transformer is a stack of such
/// blocks without a final norm (the caller adds its own output norm).

#include <cstdint>
#include <vector>

#include <torch/arg.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "trajcat/nn/attention.h"
#include "trajcat/nn/rms_norm.h"
#include "trajcat/nn/rotary.h"

namespace trajcat::nn {

struct TransformerBlockOptions {
  TransformerBlockOptions(int64_t d_model, int64_t heads) : d_model_(d_model), heads_(heads) {}
  TORCH_ARG(int64_t, d_model);
  TORCH_ARG(int64_t, heads);
  TORCH_ARG(int64_t, ffn_mult) = 4;  ///< FFN hidden width = ffn_mult · d_model
};

class TransformerBlockImpl : public torch::nn::Module {
 public:
  explicit TransformerBlockImpl(const TransformerBlockOptions& options);

  /// x [B, L, d_model] → [B, L, d_model]; mask and rotary as MultiHeadAttention::forward.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask = {},
                        const RotaryPositions& rotary = {});

  /// The same with a context prepared once for all blocks (nn::attention_context).
  torch::Tensor forward_with(const torch::Tensor& x, const AttentionContext& context);

  /// Rows [start, start + count) of forward_with, [B, count, d_model]: attention queries and
  /// the FFN for those rows only (MultiHeadAttention::forward_rows_with).
  torch::Tensor forward_rows_with(const torch::Tensor& x, const AttentionContext& context,
                                  int64_t start, int64_t count);

 private:
  TransformerBlockOptions options_;
  RMSNorm attention_norm_{nullptr};
  MultiHeadAttention attention_{nullptr};
  RMSNorm ffn_norm_{nullptr};
  torch::nn::Linear ffn_in_{nullptr};
  torch::nn::Linear ffn_out_{nullptr};
};
TORCH_MODULE(TransformerBlock);

struct TransformerOptions {
  TransformerOptions(int64_t d_model, int64_t heads, int64_t layers)
      : d_model_(d_model), heads_(heads), layers_(layers) {}
  TORCH_ARG(int64_t, d_model);
  TORCH_ARG(int64_t, heads);
  TORCH_ARG(int64_t, layers);  ///< number of blocks, ≥ 1
  TORCH_ARG(int64_t, ffn_mult) = 4;
};

class TransformerImpl : public torch::nn::Module {
 public:
  explicit TransformerImpl(const TransformerOptions& options);

  /// x [B, L, d_model] → [B, L, d_model] through every block with the same mask and rotary.
  /// The mask's additive bias and the rotary cos/sin table are computed once for all blocks.
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& mask = {},
                        const RotaryPositions& rotary = {});

  /// forward(x, mask, rotary).narrow(1, start, count), [B, count, d_model], for callers that
  /// read only some output tokens (CAT's encoder its K registers, its decoder the N queries, a
  /// policy its targets): the last block computes only those rows (the others are needed as
  /// keys and values up to the last block, not after it). Same result up to float rounding.
  /// Throws trajcat::Error when the rows are not inside x's L tokens.
  torch::Tensor forward_rows(torch::Tensor x, int64_t start, int64_t count,
                             const torch::Tensor& mask = {}, const RotaryPositions& rotary = {});

  const TransformerOptions& options() const { return options_; }

 private:
  TransformerOptions options_;
  std::vector<TransformerBlock> blocks_;
};
TORCH_MODULE(Transformer);

}  // namespace trajcat::nn
