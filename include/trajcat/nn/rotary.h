#pragma once
/// F-RoPE: rotary position embedding in continuous time (CAT paper, "Frequency Alignment").
/// A token at time s seconds has its query/key channel pairs (x_i, x_{i+h/2}) rotated by
/// θ_i = s · time_scale · base^(−2i/h), i < h/2, h = head dim. Since s = t / fs, step t at fs
/// and step 2t at 2·fs get the same rotation, and q·k after rotation depends only on the time
/// difference of the two tokens. Timestamps may be any real numbers.

#include <cstdint>

#include <ATen/core/Tensor.h>
#include <torch/arg.h>

namespace trajcat::nn {

struct RotaryOptions {
  TORCH_ARG(double, time_scale) = 100.0;  ///< position units per second (100: 10 ms units)
  TORCH_ARG(double, base) = 10000.0;      ///< frequency base (> 1)
};

/// cos θ and sin θ of frope_angles, [B or 1, 1, L, head_dim / 2]. Computing them is most of
/// the cost of F-RoPE at small sizes, so a Transformer computes one table per forward pass and
/// shares it across its layers and between queries and keys.
struct RotaryTable {
  at::Tensor cos;
  at::Tensor sin;

  bool defined() const { return cos.defined(); }
};

/// Where each token of a sequence sits in time. An undefined `seconds` means "no rotary".
struct RotaryPositions {
  at::Tensor seconds;  ///< [B or 1, L] floating: time of each token in seconds
  at::Tensor active;   ///< [B or 1, L] bool: true = rotate this token; undefined = rotate all
  RotaryOptions options;
  /// Optional precomputed rotary_table(*this, head_dim, dtype); when defined, attention uses it
  /// instead of recomputing (it must match `seconds`, `active` and `options`).
  RotaryTable table;

  bool defined() const { return seconds.defined(); }
};

/// Times of steps 0..n−1 at rate fs: fs [B] (Hz, > 0) → [B, n] seconds, t / fs, in fs's dtype.
at::Tensor step_seconds(int64_t n, const at::Tensor& fs);

/// Rotation angles θ [B or 1, L, head_dim / 2] in `dtype`; 0 (identity) for inactive tokens.
/// Throws trajcat::Error on odd head_dim or malformed positions.
at::Tensor frope_angles(const RotaryPositions& positions, int64_t head_dim, at::ScalarType dtype);

/// Rotates x [B, H, L, head_dim] by angles [B or 1, L, head_dim / 2] (from frope_angles):
/// out_i = x_i cos θ_i − x_{i+h/2} sin θ_i, out_{i+h/2} = x_i sin θ_i + x_{i+h/2} cos θ_i.
at::Tensor apply_rotation(const at::Tensor& x, const at::Tensor& angles);

/// cos and sin of frope_angles(positions, head_dim, dtype), shaped for apply_rotation.
RotaryTable rotary_table(const RotaryPositions& positions, int64_t head_dim, at::ScalarType dtype);

/// Rotates x [..., B, H, L, head_dim] (any leading dims: queries and keys may be stacked) by a
/// table [B or 1, 1, L, head_dim / 2]; the same formula as apply_rotation. Returns a new
/// contiguous tensor.
at::Tensor apply_rotation(const at::Tensor& x, const RotaryTable& table);

/// frope_angles + apply_rotation for x [B, H, L, head_dim] → same shape.
at::Tensor apply_frope(const at::Tensor& x, const RotaryPositions& positions);

}  // namespace trajcat::nn
