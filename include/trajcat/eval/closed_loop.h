#pragma once
/// Closed-loop evaluation of a policy in a simulated task (`trajcat eval`): episodes from
/// seeds seed, seed+1, ..., the policy executed with receding horizon at the control rate,
/// success rate with a Wilson 95% interval, mean time to success and failures by type.
///
/// Failure types: "dropped_object" (the task's grasped object rose ≥ 2 cm above its start at
/// some point and ended < 1 cm above it), "never_grasped" (it never rose 2 cm; tasks with an
/// object to pick up), "timeout" (any other run out of time), "sim_error" (the simulator
/// rejected the state, e.g. NaN after an unstable contact: the episode ends there).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/eval/wilson.h"
#include "trajcat/sim/controller.h"
#include "trajcat/sim/task.h"

namespace trajcat::policy {
class Policy;
struct PolicyConfig;
}  // namespace trajcat::policy

namespace trajcat::eval {

struct ClosedLoopOptions {
  std::string task;
  double fs = 20.0;  ///< control rate (Hz)
  int episodes = 50;
  uint64_t seed = 0;        ///< episode i uses seed + i for the scene and the policy noise
  int64_t execute = 0;      ///< actions executed per prediction (0 = ⌊N/2⌋)
  double time_limit_s = 0;  ///< 0 = the task's own
  sim::ControllerConfig controller;
  std::string render_dir;  ///< write MP4s of the first render_episodes episodes here ("" = none)
  int render_episodes = 3;
  std::string camera;  ///< "" = the task's camera
  /// Cameras the actor sees: each rendered at image_size² into the observation as
  /// "<camera>_image" (H·W·3 values 0..255, camera_input.h) whenever the actor needs an
  /// observation. evaluate_policy fills them from the policy's config.
  std::vector<std::string> cameras;
  int image_size = 84;
  bool quiet = false;
  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
};

struct EpisodeOutcome {
  uint64_t seed = 0;
  bool success = false;
  std::string failure;  ///< "" on success, else a failure type (file comment)
  int64_t steps = 0;
  double time_s = 0;  ///< simulated seconds until success or the end
  int64_t predictions = 0;
  int64_t clipped = 0;      ///< action components clipped to [-1, 1]
  int64_t undecodable = 0;  ///< token policies: predictions that did not decode (held instead)
  std::string error;        ///< the simulator's message for sim_error
};

struct ClosedLoopReport {
  std::string task;
  double fs = 0;
  int64_t episodes = 0;
  int64_t successes = 0;
  double success_rate = 0;
  Interval interval;                  ///< Wilson 95%
  double mean_time_to_success_s = 0;  ///< over successful episodes (NaN if none)
  std::map<std::string, int64_t> failures;
  std::vector<EpisodeOutcome> outcomes;
  std::vector<std::string> videos;
  double wall_s = 0;
  /// What a real-time actor measured (serve/remote_eval.h: deadlines missed, latency, queue
  /// depth); null otherwise.
  nlohmann::json runtime;
  nlohmann::json to_json() const;
  static ClosedLoopReport from_json(const nlohmann::json& json);
};

/// Where a closed-loop episode's actions come from: the policy in process (receding horizon),
/// or a policy server through the robot-side runtime (serve/remote_eval.h).
class EpisodeActor {
 public:
  virtual ~EpisodeActor() = default;
  /// An episode with this seed starts from `obs`.
  virtual void start(uint64_t seed, const sim::Observation& obs) = 0;
  /// The action for control step `step` (simulated time step / fs).
  virtual std::vector<float> act(const sim::Observation& obs, int64_t step) = 0;
  /// Predictions made so far (all episodes).
  virtual int64_t predictions() const = 0;
  /// Of those, predictions that did not decode and were replaced by holding (token policies).
  virtual int64_t undecodable() const { return 0; }
  /// Whether act() at the next step reads its observation (camera frames are rendered only
  /// then); true unless the actor knows it will execute a queued action.
  virtual bool needs_observation() const { return true; }
};

/// Episodes seed, seed + 1, ... of options.task driven by `actor`.
ClosedLoopReport evaluate_actor(EpisodeActor& actor, const ClosedLoopOptions& options);

/// `options` with the cameras and image size a policy sees (PolicyConfig::cameras named
/// "<camera>_image", square RGB). Throws trajcat::Error for streams the suite cannot render.
ClosedLoopOptions with_policy_cameras(const policy::PolicyConfig& config,
                                      ClosedLoopOptions options);

/// evaluate_actor with the policy in process, receding horizon (options.execute); the policy's
/// cameras are rendered for it (with_policy_cameras).
ClosedLoopReport evaluate_policy(policy::Policy& policy, const ClosedLoopOptions& options);

}  // namespace trajcat::eval
