#include "trajcat/codec/chunk_augment.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

namespace trajcat::codec {
namespace {

/// Uniform numbers in [−1, 1), [B, 1, D]: rows [first, first + B) of a [global, 1, D] draw
/// from the generator of (seed, step, stream). Stream 0 is the shift's, as before streams.
at::Tensor draw_uniform(const ChunkTensors& batch, const AugmentDraw& d, uint64_t stream) {
  at::Generator gen = at::detail::createCPUGenerator(d.seed * 0x9E3779B97F4A7C15ULL +
                                                     static_cast<uint64_t>(d.step) + 1 +
                                                     stream * 0xD1B54A32D192ED03ULL);
  const int64_t B = batch.actions.size(0), D = batch.actions.size(2);
  const int64_t global = d.global_batch > 0 ? d.global_batch : B;
  return (at::rand({global, 1, D}, gen, at::kFloat) * 2.0 - 1.0).narrow(0, d.first, B);
}

}  // namespace

void augment_shift(ChunkTensors& batch, double shift, const AugmentDraw& draw) {
  batch.actions = batch.actions + draw_uniform(batch, draw, 0) * shift;
}

void augment_scale(ChunkTensors& batch, double log_range, const AugmentDraw& draw) {
  const at::Tensor real = batch.mask.unsqueeze(2).to(at::kFloat);  // [B, N, 1]
  const at::Tensor mean =
      (batch.actions * real).sum(1, /*keepdim=*/true) / real.sum(1, true).clamp_min(1.0);
  const at::Tensor gain = (draw_uniform(batch, draw, 1) * log_range).exp();
  batch.actions = mean + (batch.actions - mean) * gain;
}

}  // namespace trajcat::codec
