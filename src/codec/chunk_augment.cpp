#include "trajcat/codec/chunk_augment.h"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

namespace trajcat::codec {
namespace {

/// The generator of (seed, step, stream): stream 0 is the shift's (as before streams), 1 the
/// gain's, 2 and 3 the rotation's.
at::Generator generator(const AugmentDraw& d, uint64_t stream) {
  return at::detail::createCPUGenerator(d.seed * 0x9E3779B97F4A7C15ULL +
                                        static_cast<uint64_t>(d.step) + 1 +
                                        stream * 0xD1B54A32D192ED03ULL);
}

/// Rows of the global batch the draws are made for.
int64_t global_rows(const ChunkTensors& batch, const AugmentDraw& d) {
  return d.global_batch > 0 ? d.global_batch : batch.actions.size(0);
}

/// Uniform numbers in [−1, 1), [B, 1, D]: rows [first, first + B) of a [global, 1, D] draw
/// from the generator of (seed, step, stream). Stream 0 is the shift's, as before streams.
at::Tensor draw_uniform(const ChunkTensors& batch, const AugmentDraw& d, uint64_t stream) {
  at::Generator gen = generator(d, stream);
  const int64_t B = batch.actions.size(0), D = batch.actions.size(2);
  return (at::rand({global_rows(batch, d), 1, D}, gen, at::kFloat) * 2.0 - 1.0)
      .narrow(0, d.first, B);
}

/// The mean of every chunk and dimension over its real steps (batch.mask), [B, 1, D].
at::Tensor real_mean(const ChunkTensors& batch) {
  const at::Tensor real = batch.mask.unsqueeze(2).to(at::kFloat);  // [B, N, 1]
  return (batch.actions * real).sum(1, /*keepdim=*/true) / real.sum(1, true).clamp_min(1.0);
}

/// Orthogonal matrices uniform over O(D) (the QR of a Gaussian matrix with R's diagonal made
/// positive), [B, D, D]: rows [first, first + B) of a global draw.
at::Tensor draw_orthogonal(const ChunkTensors& batch, const AugmentDraw& d, uint64_t stream) {
  at::Generator gen = generator(d, stream);
  const int64_t B = batch.actions.size(0), D = batch.actions.size(2);
  const at::Tensor g =
      at::randn({global_rows(batch, d), D, D}, gen, at::kDouble).narrow(0, d.first, B);
  auto [q, r] = at::linalg_qr(g);
  const at::Tensor sign = at::diagonal(r, 0, 1, 2).sign();  // [B, D]; never 0 for a Gaussian
  return (q * sign.unsqueeze(1)).to(at::kFloat);
}

}  // namespace

void augment_shift(ChunkTensors& batch, double shift, const AugmentDraw& draw) {
  batch.actions = batch.actions + draw_uniform(batch, draw, 0) * shift;
}

void augment_scale(ChunkTensors& batch, double log_range, const AugmentDraw& draw) {
  const at::Tensor mean = real_mean(batch);
  const at::Tensor gain = (draw_uniform(batch, draw, 1) * log_range).exp();
  batch.actions = mean + (batch.actions - mean) * gain;
}

void augment_rotate(ChunkTensors& batch, double probability, const AugmentDraw& draw) {
  const int64_t B = batch.actions.size(0), D = batch.actions.size(2);
  at::Tensor q = draw_orthogonal(batch, draw, 2);                                  // [B, D, D]
  const at::Tensor keep = (draw_uniform(batch, draw, 3).select(2, 0) * 0.5 + 0.5)  // [B, 1]
                              .ge(probability)
                              .view({B, 1, 1});
  q = at::where(keep, at::eye(D, q.options()).expand({B, D, D}), q);
  const at::Tensor mean = real_mean(batch);
  batch.actions = mean + at::bmm(batch.actions - mean, q.transpose(1, 2));
}

}  // namespace trajcat::codec
