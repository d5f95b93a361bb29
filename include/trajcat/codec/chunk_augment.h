#pragma once
/// Training-time augmentations of normalized chunks (codec/chunk_tensors.h), as the tokenizer
/// trainer applies them: random draws per chunk and dimension from a generator seeded by
/// (seed, step), so a resumed run draws the same ones, drawn for the global batch of
/// `global_batch` rows of which `batch` holds rows [first, first + B) (a data-parallel shard;
/// first = 0 and global_batch = B alone). Validation is never augmented.
#include <cstdint>

#include "trajcat/codec/chunk_tensors.h"

namespace trajcat::codec {

/// Which rows of the global batch `batch` holds, and the run's seed and step.
struct AugmentDraw {
  uint64_t seed = 0;
  int64_t step = 0;
  int64_t global_batch = 0;  ///< 0 = batch.actions.size(0)
  int64_t first = 0;
};

/// Adds a constant offset per chunk and dimension, uniform in [−shift, shift] (normalized
/// units), to batch.actions [B, N, D]: teaches the codec levels it has not seen instead of the
/// training poses.
void augment_shift(ChunkTensors& batch, double shift, const AugmentDraw& draw);

/// Scales every chunk's motion about its own mean over its real steps (batch.mask) by a gain
/// exp(u) per chunk and dimension, u uniform in [−log_range, log_range]: teaches the codec
/// motions larger and smaller than the training ones (another task, another rate's deltas).
/// The mean of every chunk and dimension is kept.
void augment_scale(ChunkTensors& batch, double log_range, const AugmentDraw& draw);

/// With probability `probability` per chunk, turns the chunk's motion about its own mean over
/// its real steps by a random orthogonal D × D matrix (uniform over O(D)): x_t' = mean +
/// Q (x_t − mean) for every step. Other chunks are unchanged. Mixing the dimensions keeps every
/// time course (a fixed basis such as the DCT codes a rotated chunk exactly as well) while
/// breaking the correlations between dimensions the training tasks happen to have, so the codec
/// cannot rely on them on a task that moves differently. D = 1 draws a sign.
void augment_rotate(ChunkTensors& batch, double probability, const AugmentDraw& draw);

}  // namespace trajcat::codec
