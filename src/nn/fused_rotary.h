#pragma once
/// F-RoPE's rotation as one kernel each way (private to trajcat_nn): libtorch 1.13 runs
/// apply_rotation's formula as six elementwise ops and a cat forward and about a dozen ops
/// backward. Same values as the formula up to float rounding; float32 CPU only.
#include <ATen/core/Tensor.h>

#include "trajcat/nn/rotary.h"

namespace trajcat::nn {

/// Whether fused_rotation takes x [B, H, L, h] or [P, B, H, L, h] (float32 CPU, last dim
/// contiguous) and the table (float32 CPU, contiguous, not requiring grad), and it is not
/// switched off by TRAJCAT_UNFUSED_ROTARY=1. Shapes are checked by the caller.
bool fused_rotation_applies(const at::Tensor& x, const RotaryTable& table);

/// apply_rotation(x, table) (nn/rotary.h) as one pass: a new contiguous tensor, differentiable
/// in x (autograd function) when grad mode is on and x requires grad.
at::Tensor fused_rotation(const at::Tensor& x, const RotaryTable& table);

}  // namespace trajcat::nn
