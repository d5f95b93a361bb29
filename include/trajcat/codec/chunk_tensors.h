#pragma once
/// Chunks from the data layer as tensors for the models: normalized actions [B, N, D], mask
/// [B, N] (bool), rates [B] (float, Hz), and the steps' times [B, N] (seconds) when the chunks
/// carry them (windows of timestamped episodes).

#include <vector>

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/rate_units.h"

namespace trajcat::codec {

struct ChunkTensors {
  at::Tensor actions;  ///< [B, N, D] float32, normalized
  at::Tensor mask;     ///< [B, N] bool, true = real step
  at::Tensor fs;       ///< [B] float32 Hz
  /// [B, N] float32 seconds after each window's first step, or undefined: step t at t / fs.
  /// Pass it to CatModel::forward / encode so timestamped windows are encoded at their times.
  at::Tensor times;
};

/// Puts a copy of the batch's actions in `units` at each chunk's rate (data/rate_units.h; the
/// identity leaves them as recorded), normalizes it with `normalizer` and wraps everything as
/// tensors (on the CPU).
ChunkTensors to_tensors(const data::ChunkBatch& batch, const data::Normalizer& normalizer,
                        const data::RateUnits& units = {});

/// The same tensors on `device` (no copy where they are there already).
ChunkTensors to_device(const ChunkTensors& t, const c10::Device& device);

/// Fixed evaluation chunks: in every episode, the full windows (no padding) starting at
/// 0, stride, 2·stride, ...; an episode shorter than one window gives its single padded window.
/// Grouped into batches of at most `batch_size` chunks of equal N.
std::vector<data::ChunkBatch> evaluation_batches(const data::Dataset& dataset,
                                                 const data::ChunkSpec& spec, int64_t stride,
                                                 int64_t batch_size);

}  // namespace trajcat::codec
