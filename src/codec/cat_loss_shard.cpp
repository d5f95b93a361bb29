#include "trajcat/codec/cat_loss_shard.h"

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/distributed.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {

CatLoss cat_loss_shard(const CatConfig& config, nn::Distributed& dist, int64_t global_batch,
                       const at::Tensor& reconstruction, const at::Tensor& latents,
                       const at::Tensor& actions, const at::Tensor& mask) {
  if (!dist.active()) return cat_loss(config, reconstruction, latents, actions, mask);
  TRAJCAT_CHECK(actions.defined() && actions.dim() == 3 && reconstruction.defined() &&
                    reconstruction.sizes() == actions.sizes() && latents.defined() &&
                    latents.dim() >= 2 && latents.size(0) == actions.size(0),
                "CAT loss: reconstruction and actions must both be [B, N, D] and latents [B, K, "
                "D_z], got {}, {} and {}",
                nn::shape_of(reconstruction), nn::shape_of(actions), nn::shape_of(latents));
  const int64_t b = actions.size(0), n = actions.size(1);
  at::Tensor per_step =
      (reconstruction - actions.to(reconstruction.options())).pow(2).sum(-1);  // [b, N]
  at::Tensor weight;  // [b, N] 1 = real step
  if (mask.defined()) {
    TRAJCAT_CHECK(mask.dim() == 2 && mask.size(0) == b && mask.size(1) == n,
                  "CAT loss: mask must be [{}, {}] like the actions, got {}", b, n,
                  nn::shape_of(mask));
    weight = mask.to(reconstruction.options().dtype(at::kBool)).to(per_step.dtype());
  } else {
    weight = at::ones({b, n}, per_step.options());
  }
  // One collective: [z̄ | real steps] per row, every rank's rows in rank order.
  at::Tensor z = latents.reshape({b, -1});
  at::Tensor rows = at::cat({z, weight.sum(1, /*keepdim=*/true).to(z.dtype())}, 1);
  at::Tensor gathered = dist.all_gather_rows(rows, global_batch);
  const int64_t zdim = z.size(1);
  std::vector<int64_t> latent_shape(latents.sizes().begin(), latents.sizes().end());
  latent_shape[0] = global_batch;
  const double real_steps = gathered.select(1, zdim).to(at::kDouble).sum().item<double>();

  CatLoss loss;
  loss.reconstruction = (per_step * weight).sum() / std::max(real_steps, 1.0);
  loss.dispersive = dispersive_loss(gathered.narrow(1, 0, zdim).reshape(latent_shape),
                                    config.dispersive_distance, config.eta);
  loss.total = loss.reconstruction + config.lambda * loss.dispersive;
  return loss;
}

}  // namespace trajcat::codec
