#pragma once
/// The CAT training objective (DESIGN.md §3, paper eq. 4–6):
///   L = L_rec + λ · L_reg,
///   L_rec = mean over real steps (b, t) of ||a_bt − â_bt||²  (squared norm over the D dims),
///   L_reg = (1/B) Σ_i log Σ_{j≠i} exp(−Dist(z̄_i, z̄_j) / η),  z̄_i = flatten(z_i) ∈ R^{K·D_z},
/// Dist = 1 − cos (cosine) or ||z̄_i − z̄_j||² / (K·D_z) (l2).

#include <ATen/core/Tensor.h>

#include "trajcat/codec/cat_config.h"

namespace trajcat::codec {

/// The loss and its parts (0-dim tensors; total carries the graph of both parts).
struct CatLoss {
  at::Tensor total;           ///< reconstruction + lambda · dispersive
  at::Tensor reconstruction;  ///< L_rec
  at::Tensor dispersive;      ///< L_reg (unweighted)
};

/// L_rec for reconstruction and actions [B, N, D] and mask [B, N] (true / nonzero = real step;
/// undefined = all real). 0 when no step is real.
at::Tensor reconstruction_loss(const at::Tensor& reconstruction, const at::Tensor& actions,
                               const at::Tensor& mask = {});

/// L_reg for latents [B, K, D_z] (or any [B, ...]). 0 when B < 2 (no pair to disperse).
/// Throws trajcat::Error when eta ≤ 0.
at::Tensor dispersive_loss(const at::Tensor& latents, DispersiveDistance distance, double eta);

/// Both parts and their sum with config.lambda, config.dispersive_distance and config.eta.
/// latents [B, K, D_z] from the encoder; the other arguments as reconstruction_loss.
CatLoss cat_loss(const CatConfig& config, const at::Tensor& reconstruction,
                 const at::Tensor& latents, const at::Tensor& actions, const at::Tensor& mask = {});

}  // namespace trajcat::codec
