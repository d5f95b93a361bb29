#pragma once
/// The CAT loss (codec/cat_loss.h) of one rank's shard of a data-parallel global batch
/// (nn/distributed.h), arranged so that the sum over ranks of the gradients equals the gradient
/// of cat_loss on the whole global batch:
///   reconstruction = Σ_{this rank's real steps} ||a − â||² / (real steps of the whole batch),
///   dispersive     = L_reg over the latents of the whole batch, all-gathered in rank order; the
///                    other ranks' latents are constants, so this rank's gradient is the part
///                    that flows through its own latents,
///   total          = reconstruction + λ · dispersive.
/// `reconstruction` is this rank's share (sum the shares over ranks for the batch's L_rec);
/// `dispersive` is the same on every rank. One all-gather per call (the latents and per-row
/// real-step counts together). World size 1: exactly cat_loss.

#include <cstdint>

#include "trajcat/codec/cat_loss.h"

namespace trajcat::nn {
class Distributed;
}

namespace trajcat::codec {

/// reconstruction, latents, actions, mask: this rank's rows (shard(global_batch) of them), as in
/// cat_loss. Throws trajcat::Error on mismatched shapes or a failed collective.
CatLoss cat_loss_shard(const CatConfig& config, nn::Distributed& dist, int64_t global_batch,
                       const at::Tensor& reconstruction, const at::Tensor& latents,
                       const at::Tensor& actions, const at::Tensor& mask = {});

}  // namespace trajcat::codec
