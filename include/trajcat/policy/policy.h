#pragma once
/// A trained policy at run time (DESIGN.md §5).
///
///   Policy policy = Policy::load("lift-cat.ckpt", /*seed=*/0);
///   data::Array2f chunk = policy.act(obs, 16.7);        // [N, D], N = round(fs · window_s)
///
///   RecedingHorizon runner(policy, 16.7);               // executes ⌊N/2⌋ actions, replans
///   std::vector<float> a = runner.next(obs);            // one action per control step
///
/// act() standardizes the observation, draws noise from the policy's own seeded generator,
/// integrates the flow with Euler steps and decodes the result at the control rate, in the
/// action units of the training data. Token policies (fast, vq) instead generate the codec's
/// tokens one at a time (greedy, or sampled at the config's temperature from the generator)
/// until the stop token or the longest stream, and decode them; a stream that is no chunk's
/// code throws UndecodableTokens (target_representation.h), which RecedingHorizon answers by
/// holding the last action. Errors (missing or NaN observation stream, unknown task,
/// impossible rate) are trajcat::Error naming what was wrong.
#include <cstdint>
#include <string>
#include <vector>

#include <ATen/core/Generator.h>
#include <c10/core/Device.h>

#include "trajcat/data/array.h"
#include "trajcat/policy/observation.h"
#include "trajcat/policy/policy_checkpoint.h"

namespace trajcat::policy {

class Policy {
 public:
  /// The model runs on `device` ("cpu", "cuda" or "cuda:N", nn/device.h); observations,
  /// noise (seeded, on the CPU) and the decoded actions stay on the CPU.
  static Policy load(const std::string& path, uint64_t seed = 0, const std::string& device = "cpu");
  Policy(LoadedPolicy loaded, uint64_t seed);
  /// Where the model runs.
  c10::Device device() const;

  /// The chunk for the window starting now at control rate fs (Hz): [N, D] actions,
  /// N = round(fs · window_s). `task` selects the task embedding ("" for a one-task policy).
  data::Array2f act(const ObservationMap& obs, double fs, const std::string& task = "");
  /// The same prediction, decoded at `times` seconds after the observation (each finite and in
  /// [0, window_s]): [len(times), D]. CAT policies decode at exactly these times (latency
  /// compensation, any rate); raw and codec policies interpolate their window at fs. Noise
  /// comes from `generator` when given (a serving session's own), else the policy's.
  data::Array2f act_at(const ObservationMap& obs, double fs, const std::vector<double>& times,
                       const std::string& task = "", at::Generator* generator = nullptr);
  /// One query of act_at_batch: its observation, task, control rate, times (as act_at) and
  /// noise source.
  struct TimedQuery {
    const ObservationMap* obs = nullptr;
    std::string task;
    double fs = 0;  ///< control rate (Hz)
    std::vector<double> times;
    at::Generator* generator = nullptr;  ///< null: the policy's own
  };
  /// act_at for several queries in one batched prediction (a server answering concurrent
  /// robots). The queries' rates may differ where their target_tokens() agree (every rate for
  /// cat and codec policies; one chunk length for raw ones). Each query draws its noise from
  /// its own generator, so its actions equal act_at's for the same generator state, up to
  /// float rounding of batched products. Throws as act_at does, naming the query.
  std::vector<data::Array2f> act_at_batch(const std::vector<TimedQuery>& queries);
  /// Tokens the backbone predicts at rate fs: K for cat and codec policies, N for raw ones.
  int64_t target_tokens(double fs) const;
  /// Restarts the noise generator (episodes are reproducible per seed).
  void reseed(uint64_t seed);
  /// fast / vq: switches constrained decoding (PolicyConfig::constrained_decoding) on or off
  /// for this runtime; the checkpoint is unchanged. Throws trajcat::Error for a flow policy.
  void set_constrained_decoding(bool on);

  const PolicyConfig& config() const { return loaded_.config; }
  const nlohmann::json& training() const { return loaded_.training; }
  int64_t steps_for(double fs) const;

 private:
  /// The predicted targets of every query: [L, D_t] each (flow: one batched sample; tokens:
  /// generated one query at a time, L varying).
  std::vector<at::Tensor> predict(const std::vector<const ObservationMap*>& obs,
                                  const std::vector<double>& fs,
                                  const std::vector<std::string>& tasks,
                                  const std::vector<at::Generator*>& generators);
  /// A token policy's stream for one query: [T, 1] ids, ending with the stop token when the
  /// head produced one within target_tokens.
  at::Tensor generate_tokens(const ObservationMap& obs, double fs, const std::string& task,
                             at::Generator& generator);
  /// One flow-matching sample of the targets [B, L, D_t] per query, query b at rate fs[b]
  /// (all with the same target_tokens).
  at::Tensor sample_targets(const std::vector<const ObservationMap*>& obs,
                            const std::vector<double>& fs, const std::vector<std::string>& tasks,
                            const std::vector<at::Generator*>& generators);
  void check_times(const std::vector<double>& times) const;
  /// The model input [B, input_dim]: each query's streams (normalized), then its cameras'
  /// centre crops (camera_input.h).
  at::Tensor model_input(const std::vector<const ObservationMap*>& obs) const;
  /// The size of one backbone product at rate fs, for nn::InferenceThreads.
  double product_flops(double fs) const;

  LoadedPolicy loaded_;
  at::Generator generator_;
};

/// Receding-horizon execution: predict a chunk, execute its first `execute` actions (default
/// ⌊N/2⌋, at least 1), then predict again from the observation at that moment. When a token
/// policy's prediction does not decode (UndecodableTokens), the next `execute` steps hold the
/// last action instead — delta dimensions (the training data's action_kinds) 0, the others
/// their last value (0 before the first action) — and the failure is counted.
class RecedingHorizon {
 public:
  RecedingHorizon(Policy& policy, double fs, int64_t execute = 0, std::string task = "");
  /// The action for this control step given the current observation.
  std::vector<float> next(const ObservationMap& obs);
  /// Forgets queued actions (start of an episode).
  void reset();
  int64_t execute_steps() const { return execute_; }
  /// True when the next call of next() predicts (it reads its observation only then).
  bool will_predict() const { return chunk_.rows == 0 || cursor_ >= execute_; }
  int64_t predictions() const { return predictions_; }
  /// Predictions that did not decode and were replaced by holding (all episodes).
  int64_t undecodable() const { return undecodable_; }

 private:
  /// execute_ rows of the hold action (see the class comment).
  data::Array2f hold_chunk() const;

  Policy& policy_;
  double fs_;
  int64_t execute_;
  std::string task_;
  std::vector<bool> delta_dims_;  ///< per action dimension: "delta" in action_kinds
  data::Array2f chunk_;
  std::vector<float> last_;  ///< the last action returned this episode
  int64_t cursor_ = 0;
  int64_t predictions_ = 0;
  int64_t undecodable_ = 0;
};

}  // namespace trajcat::policy
