#include "trajcat/nn/rotary.h"

#include <ATen/ATen.h>

#include "nn/fused_rotary.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::nn {

at::Tensor step_seconds(int64_t n, const at::Tensor& fs) {
  TRAJCAT_CHECK(n >= 1, "step_seconds: number of steps must be >= 1, got {}", n);
  TRAJCAT_CHECK(fs.defined() && fs.dim() == 1 && fs.is_floating_point(),
                "step_seconds: fs must be a floating [B] tensor, got {}", shape_of(fs));
  at::Tensor steps = at::arange(n, fs.options());
  return steps.unsqueeze(0) / fs.unsqueeze(1);
}

at::Tensor frope_angles(const RotaryPositions& positions, int64_t head_dim, at::ScalarType dtype) {
  TRAJCAT_CHECK(head_dim >= 2 && head_dim % 2 == 0, "F-RoPE: head dim must be even, got {}",
                head_dim);
  const at::Tensor& s = positions.seconds;
  TRAJCAT_CHECK(s.defined() && s.dim() == 2 && s.is_floating_point(),
                "F-RoPE: positions must be a floating [B, L] tensor of seconds, got {}",
                shape_of(s));
  TRAJCAT_CHECK(positions.options.base() > 1, "F-RoPE: base must be > 1, got {}",
                positions.options.base());
  const int64_t half = head_dim / 2;
  at::Tensor exponent = at::arange(half, s.options().dtype(at::kDouble)) * (2.0 / head_dim);
  at::Tensor inv_freq = at::pow(positions.options.base(), -exponent).to(dtype);
  at::Tensor angles =
      (s.to(dtype) * positions.options.time_scale()).unsqueeze(-1) * inv_freq;  // [B, L, half]
  if (positions.active.defined()) {
    const at::Tensor& a = positions.active;
    TRAJCAT_CHECK(a.dim() == 2 && a.scalar_type() == at::kBool && a.size(1) == s.size(1),
                  "F-RoPE: active mask must be bool [B or 1, {}], got {} ({})", s.size(1),
                  shape_of(a), c10::toString(a.scalar_type()));
    angles = angles * a.unsqueeze(-1).to(dtype);
  }
  return angles;
}

at::Tensor apply_rotation(const at::Tensor& x, const at::Tensor& angles) {
  TRAJCAT_CHECK(x.dim() == 4 && angles.dim() == 3 && x.size(2) == angles.size(1) &&
                    x.size(3) == 2 * angles.size(2) &&
                    (angles.size(0) == 1 || angles.size(0) == x.size(0)),
                "F-RoPE: expected x [B, H, L, h] and angles [B or 1, L, h/2], got {} and {}",
                shape_of(x), shape_of(angles));
  const int64_t half = angles.size(2);
  at::Tensor cos = angles.cos().unsqueeze(1);  // [B, 1, L, half]
  at::Tensor sin = angles.sin().unsqueeze(1);
  at::Tensor x1 = x.narrow(-1, 0, half);
  at::Tensor x2 = x.narrow(-1, half, half);
  return at::cat({x1 * cos - x2 * sin, x1 * sin + x2 * cos}, -1);
}

RotaryTable rotary_table(const RotaryPositions& positions, int64_t head_dim, at::ScalarType dtype) {
  at::Tensor angles = frope_angles(positions, head_dim, dtype).unsqueeze(1);  // [B, 1, L, half]
  return RotaryTable{angles.cos(), angles.sin()};
}

at::Tensor apply_rotation(const at::Tensor& x, const RotaryTable& table) {
  TRAJCAT_CHECK(table.defined() && table.cos.dim() == 4 && x.dim() >= 4 &&
                    x.size(-2) == table.cos.size(2) && x.size(-1) == 2 * table.cos.size(3) &&
                    (table.cos.size(0) == 1 || table.cos.size(0) == x.size(-4)),
                "F-RoPE: expected x [..., B, H, L, h] and a table [B or 1, 1, L, h/2], got {} and "
                "{}",
                shape_of(x), shape_of(table.cos));
  if (fused_rotation_applies(x, table)) return fused_rotation(x, table);
  const int64_t half = table.cos.size(3);
  at::Tensor x1 = x.narrow(-1, 0, half);
  at::Tensor x2 = x.narrow(-1, half, half);
  return at::cat({x1 * table.cos - x2 * table.sin, x1 * table.sin + x2 * table.cos}, -1);
}

at::Tensor apply_frope(const at::Tensor& x, const RotaryPositions& positions) {
  TRAJCAT_CHECK(x.dim() == 4, "F-RoPE: x must be [B, H, L, head_dim], got {}", shape_of(x));
  return apply_rotation(x, frope_angles(positions, x.size(3), x.scalar_type()));
}

}  // namespace trajcat::nn
