#pragma once
/// Scripted experts: one per task, producing the same delta end-effector actions a policy
/// would (controller.h), at any control rate. Their motion is planned in continuous time
/// (seconds), so one expert gives the same motion at 10 Hz and at 50 Hz — only the per-step
/// actions shrink. Human-like variability, all drawn from the episode seed: per-segment speed
/// and minimum-jerk timing, waypoint noise, occasional pauses, occasional misses followed by a
/// small correction, slow hand tremor, and re-grasps when a grasp fails.

#include <cstdint>
#include <memory>
#include <string>

#include "trajcat/sim/controller.h"
#include "trajcat/sim/task.h"

namespace trajcat::sim {

struct ExpertConfig {
  bool variability = true;   ///< false: nominal speeds, no noise, pauses or misses
  double speed_scale = 1.0;  ///< multiplies every sampled speed (0.5 = twice as slow)
};

class Expert {
 public:
  virtual ~Expert() = default;
  /// Starts an episode; `seed` drives the variability (independent of the scene's stream).
  virtual void reset(uint64_t seed) = 0;
  /// The action for the current observation: arm components are the desired per-step
  /// displacement / d_max (controller.h), within the velocity limit ±speed_limit() so never
  /// clipped; the gripper within [-1, 1].
  virtual Action act(const Observation& obs) = 0;
};

/// The expert for `task` at control rate `fs` with the environment's controller settings
/// (it divides its per-step displacements by the same d_max = v_max / f_ref, w_max / f_ref and
/// keeps them within the same velocity limit). Throws trajcat::Error for an unknown task.
std::unique_ptr<Expert> make_expert(const std::string& task, double fs,
                                    const ControllerConfig& controller,
                                    const ExpertConfig& config = {});

}  // namespace trajcat::sim
