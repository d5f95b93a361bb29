#pragma once
/// Policy checkpoints: one checksummed file (core/checkpoint_file.h) holding everything a
/// deployed policy needs — config, observation normalizer, representation (with the CAT
/// tokenizer embedded for "cat"), model parameters — plus the optimizer and training state
/// for resume. Sections: format {"kind": "trajcat.policy", "version": 1}, config,
/// obs_normalizer, representation (+ tokenizer blob), model, optimizer, training.
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/data/normalizer.h"
#include "trajcat/policy/policy_model.h"
#include "trajcat/policy/target_representation.h"

namespace torch::optim {
class Optimizer;
}

namespace trajcat::policy {

struct LoadedPolicy {
  PolicyConfig config;
  data::Normalizer obs_normalizer;
  std::shared_ptr<TargetRepresentation> representation;
  PolicyNet model{nullptr};  ///< in eval mode
  nlohmann::json training;
  std::optional<std::string> optimizer_state;
};

/// Writes atomically; `optimizer` may be null (a deployable file without resume state).
void save_policy_checkpoint(const std::string& path, const PolicyConfig& config,
                            const data::Normalizer& obs_normalizer,
                            const TargetRepresentation& representation, PolicyNet& model,
                            torch::optim::Optimizer* optimizer, const nlohmann::json& training);

/// Verifies and loads; throws trajcat::Error naming the file and the bad part.
LoadedPolicy load_policy_checkpoint(const std::string& path);

}  // namespace trajcat::policy
