#pragma once
// The token-stream representation of fast / vq policies (target_representation.h), for
// load_representation.
#include <memory>

#include "trajcat/policy/target_representation.h"

namespace trajcat::policy {

/// The "fast" / "vq" representation saved in `reader` (its embedded codec verified).
std::unique_ptr<TargetRepresentation> load_token_representation(const CheckpointReader& reader);

}  // namespace trajcat::policy
