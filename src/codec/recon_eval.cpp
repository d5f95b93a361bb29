#include "trajcat/codec/recon_eval.h"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <nlohmann/json.hpp>

#include "trajcat/codec/chunk_tensors.h"
#include "trajcat/codec/latent_refine.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/device.h"

namespace trajcat::codec {

nlohmann::json ReconMetrics::to_json() const {
  return {{"fs", fs},
          {"chunks", chunks},
          {"values", values},
          {"nmse", nmse},
          {"nmse_clipped", nmse_clipped},
          {"mae", mae},
          {"max_abs", max_abs},
          {"dim_mse", dim_mse}};
}

namespace {

/// The model's reconstruction of a batch (normalized units), through refined latents when
/// refine.steps > 0.
at::Tensor reconstruct(CatModel& model, const ChunkTensors& on, const LatentRefineOptions& refine) {
  if (refine.steps == 0) return model->forward(on.actions, on.fs, on.mask, on.times).reconstruction;
  const at::Tensor& times = on.times;  // seconds after each window's first step, or undefined
  at::Tensor z = model->encode(on.actions, on.fs, on.mask, on.times);
  z = refine_latents(model, z, on.actions, on.fs, on.mask, times, refine);
  return times.defined() ? model->decode_at(z, times, on.fs)
                         : model->decode(z, on.fs, on.actions.size(1));
}

}  // namespace

ReconMetrics evaluate_reconstruction(CatModel& model, const data::Normalizer& normalizer,
                                     const data::Dataset& dataset, const data::ChunkSpec& spec,
                                     int64_t stride, int64_t batch_size,
                                     const data::RateUnits& units,
                                     const LatentRefineOptions& refine) {
  refine.validate();
  torch::NoGradGuard no_grad;
  const bool was_training = model->is_training();
  model->eval();
  ReconMetrics m;
  std::vector<double> rates = dataset.rates();
  m.fs = rates.size() == 1 ? rates.front() : 0.0;
  const int64_t D = dataset.action_dim();
  at::Tensor sq_sum = at::zeros({D}, at::kDouble);
  double sq_clipped = 0.0, abs_sum = 0.0;
  // Targets: the recorded actions under the same affine map, never clipped (the headline), and
  // the same clipped to [−1, 1] (the figure reported before normalization stopped clipping).
  const data::Normalizer affine = normalizer.with_clip(false);
  const bool quantile = normalizer.mode() == data::NormMode::kQuantile;
  std::vector<double> scale = normalizer.scale();
  at::Tensor live = at::empty({D}, at::kDouble);  // 0 on constant dims (denormalized exactly)
  for (int64_t d = 0; d < D; ++d) live[d] = scale[static_cast<size_t>(d)] > 0 ? 1.0 : 0.0;
  for (const data::ChunkBatch& batch : evaluation_batches(dataset, spec, stride, batch_size)) {
    ChunkTensors t = to_tensors(batch, normalizer, units);  // the model's input, as in training
    at::Tensor target = to_tensors(batch, affine, units).actions.to(at::kDouble);
    const ChunkTensors on = to_device(t, nn::module_device(*model));  // the model's device
    at::Tensor recon = reconstruct(model, on, refine).cpu();
    at::Tensor pred = recon.to(at::kDouble);
    if (quantile && normalizer.options().clip) pred = pred.clamp(-1.0, 1.0);  // as denormalized
    at::Tensor real = t.mask.unsqueeze(-1).to(at::kDouble) * live;            // [B, N, D]
    at::Tensor diff = (pred - target) * real;
    sq_sum += diff.pow(2).sum(at::IntArrayRef{0, 1});
    at::Tensor target_clipped = quantile ? target.clamp(-1.0, 1.0) : target;
    sq_clipped += ((pred - target_clipped) * real).pow(2).sum().item<double>();
    at::Tensor decoded = recon.to(at::kFloat).contiguous().clone();
    normalizer.denormalize(decoded.data_ptr<float>(), batch.batch * batch.steps);
    units.chunks_from_rate_free(decoded.data_ptr<float>(), batch.batch, batch.steps, batch.dim,
                                batch.fs.data());
    at::Tensor raw = at::from_blob(const_cast<float*>(batch.actions.data()),
                                   {batch.batch, batch.steps, batch.dim}, at::kFloat);
    at::Tensor abs_err =
        (decoded.to(at::kDouble) - raw.to(at::kDouble)).abs() * t.mask.unsqueeze(-1);
    abs_sum += abs_err.sum().item<double>();
    m.max_abs = std::max(m.max_abs, abs_err.max().item<double>());
    m.chunks += batch.batch;
    m.values += t.mask.sum().item<int64_t>() * D;
  }
  TRAJCAT_CHECK(m.values > 0, "{}: no chunk to evaluate", dataset.source);
  const double per_dim = static_cast<double>(m.values / D);
  at::Tensor dim_mse = sq_sum / per_dim;
  m.dim_mse.assign(dim_mse.data_ptr<double>(), dim_mse.data_ptr<double>() + D);
  m.nmse = dim_mse.mean().item<double>();
  m.nmse_clipped = sq_clipped / static_cast<double>(m.values);
  m.mae = abs_sum / static_cast<double>(m.values);
  if (was_training) model->train();
  return m;
}

}  // namespace trajcat::codec
