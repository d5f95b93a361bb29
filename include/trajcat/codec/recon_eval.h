#pragma once
/// Reconstruction fidelity of a CAT model on held-out chunks (eval-recon, validation).
///
/// Chunks: codec/chunk_tensors.h evaluation_batches (full windows at a stride). Per chunk the
/// actions are normalized, encoded, decoded at the same step times and compared over the real
/// steps. nmse is against the recorded actions: the decoded output (clipped to [−1, 1] when the
/// normalizer clips, as denormalize would) minus the recorded actions under the normalizer's
/// affine map without any clip, squared and averaged, so values beyond the training range count
/// in full (quantile: units where the training q01–q99 range spans 2; constant dimensions are
/// reproduced exactly and count 0). nmse_clipped compares with the recorded actions clipped to
/// [−1, 1] instead (the pre-unclipped figure; equal to nmse for mean_std). mae and max_abs are
/// in the data's own units (the decoded actions denormalized against the raw actions).
/// With rate units (a tokenizer that stores delta dimensions per second, data/rate_units.h) the
/// normalized figures are in those units: a delta dimension's error counts × fs before the
/// normalizer's scale, as the model sees it; mae and max_abs stay in recorded units.

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "trajcat/codec/cat_model.h"
#include "trajcat/codec/latent_refine.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/rate_units.h"

namespace trajcat::codec {

struct ReconMetrics {
  double fs = 0.0;  ///< Hz (0 when the set mixes rates)
  int64_t chunks = 0;
  int64_t values = 0;           ///< real steps × D compared
  double nmse = 0.0;            ///< against the recorded actions, normalized units (see top)
  double nmse_clipped = 0.0;    ///< against the recorded actions clipped to [−1, 1]
  double mae = 0.0;             ///< mean absolute error, data units
  double max_abs = 0.0;         ///< largest absolute error, data units
  std::vector<double> dim_mse;  ///< per dimension, as nmse
  nlohmann::json to_json() const;
};

/// Evaluates `model` (switched to eval mode, no gradients) on `dataset`; `units` are the
/// tokenizer's rate units (identity: actions as recorded). With refine.steps > 0 every chunk is
/// decoded from its refined latents (codec/latent_refine.h) instead of the encoder's.
ReconMetrics evaluate_reconstruction(CatModel& model, const data::Normalizer& normalizer,
                                     const data::Dataset& dataset, const data::ChunkSpec& spec,
                                     int64_t stride, int64_t batch_size = 256,
                                     const data::RateUnits& units = {},
                                     const LatentRefineOptions& refine = {});

}  // namespace trajcat::codec
