#include "trajcat/codec/cat_loss.h"

#include <limits>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {

at::Tensor reconstruction_loss(const at::Tensor& reconstruction, const at::Tensor& actions,
                               const at::Tensor& mask) {
  TRAJCAT_CHECK(actions.defined() && actions.dim() == 3 && reconstruction.defined() &&
                    reconstruction.sizes() == actions.sizes(),
                "CAT loss: reconstruction and actions must both be [B, N, D], got {} and {}",
                nn::shape_of(reconstruction), nn::shape_of(actions));
  at::Tensor per_step =
      (reconstruction - actions.to(reconstruction.options())).pow(2).sum(-1);  // [B, N]
  if (!mask.defined()) return per_step.mean();
  TRAJCAT_CHECK(
      mask.dim() == 2 && mask.size(0) == actions.size(0) && mask.size(1) == actions.size(1),
      "CAT loss: mask must be [{}, {}] like the actions, got {}", actions.size(0), actions.size(1),
      nn::shape_of(mask));
  at::Tensor weight = mask.to(reconstruction.options().dtype(at::kBool)).to(per_step.dtype());
  return (per_step * weight).sum() / weight.sum().clamp_min(1.0);
}

at::Tensor dispersive_loss(const at::Tensor& latents, DispersiveDistance distance, double eta) {
  TRAJCAT_CHECK(eta > 0, "CAT dispersive loss: eta must be > 0, got {}", eta);
  TRAJCAT_CHECK(latents.defined() && latents.dim() >= 2,
                "CAT dispersive loss: latents must be [B, K, D_z], got {}", nn::shape_of(latents));
  const int64_t B = latents.size(0);
  if (B < 2) return at::zeros({}, latents.options());
  at::Tensor z = latents.reshape({B, -1});  // [B, K·D_z]
  at::Tensor dist;
  if (distance == DispersiveDistance::kCosine) {
    at::Tensor unit = z / z.norm(2, -1, /*keepdim=*/true).clamp_min(1e-12);
    dist = 1.0 - at::matmul(unit, unit.t());
  } else {
    at::Tensor diff = z.unsqueeze(1) - z.unsqueeze(0);  // [B, B, K·D_z]
    dist = diff.pow(2).sum(-1) / static_cast<double>(z.size(1));
  }
  at::Tensor logits = (-dist / eta)
                          .masked_fill(at::eye(B, latents.options().dtype(at::kBool)),
                                       -std::numeric_limits<double>::infinity());
  return at::logsumexp(logits, 1).mean();
}

CatLoss cat_loss(const CatConfig& config, const at::Tensor& reconstruction,
                 const at::Tensor& latents, const at::Tensor& actions, const at::Tensor& mask) {
  CatLoss loss;
  loss.reconstruction = reconstruction_loss(reconstruction, actions, mask);
  loss.dispersive = dispersive_loss(latents, config.dispersive_distance, config.eta);
  loss.total = loss.reconstruction + config.lambda * loss.dispersive;
  return loss;
}

}  // namespace trajcat::codec
