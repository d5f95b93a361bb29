#pragma once
/// CAT checkpoints: everything needed to use a trained tokenizer or to resume its training
/// exactly, in one checksummed file (core/checkpoint_file.h).
///
/// Sections: "config" (CatConfig JSON), "normalizer" (data::Normalizer JSON), "rate_units"
/// (data::RateUnits JSON, only when not the identity: the units the normalizer applies to, delta
/// dimensions per second; absent in older files, read as the identity), "model" (libtorch
/// archive of the parameters), "training" (step, options, data description, sampler state,
/// metrics summary), and for resumable checkpoints "optimizer" (libtorch archive of AdamW).
/// A run that averages its weights (CatTrainOptions::ema) stores the average as "model", the
/// weights the tokenizer is used with, and the optimizer's own weights as "training_model", the
/// ones a resumed run continues from.

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/codec/cat_config.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/rate_units.h"

namespace torch::optim {
class Optimizer;
}

namespace trajcat {
class CheckpointReader;
}

namespace trajcat::codec {

/// Writes the checkpoint atomically. `optimizer` may be null (inference-only file);
/// `training_model`, the optimizer's weights when `model` holds their average, may be null;
/// `rate_units` are the units the actions are in before `normalizer` (identity: as recorded).
void save_cat_checkpoint(const std::string& path, const CatConfig& config,
                         const data::Normalizer& normalizer, CatModel& model,
                         torch::optim::Optimizer* optimizer, const nlohmann::json& training,
                         const torch::nn::Module* training_model = nullptr,
                         const data::RateUnits& rate_units = {});

struct LoadedCat {
  CatConfig config;
  data::Normalizer normalizer;
  data::RateUnits rate_units;  ///< identity unless the file has a "rate_units" section
  CatModel model{nullptr};
  nlohmann::json training;
  std::optional<std::string> optimizer_state;  ///< libtorch archive bytes, when saved
  /// The optimizer's weights when `model` holds their average (section "training_model",
  /// verified against the config like "model"), else null.
  CatModel training_model{nullptr};
  int64_t parameter_count = 0;
};

/// Reads and verifies a checkpoint (checksums, sections, config validity, that the parameters
/// match the config). Throws trajcat::Error naming the file and the problem.
LoadedCat load_cat_checkpoint(const std::string& path);

/// The same on an already verified checkpoint, with the CAT sections named `prefix` + "config",
/// "normalizer", "training", "model", "optimizer" ("" in a tokenizer file; codec files and
/// policy checkpoints embed them under their own prefix). Does not check the "format" section.
LoadedCat read_cat_checkpoint(const CheckpointReader& reader, const std::string& prefix = "");

}  // namespace trajcat::codec
