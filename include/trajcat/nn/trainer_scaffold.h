#pragma once
/// The scaffold every trainer shares (the CAT tokenizer's and the policy's, alone or
/// data-parallel), written once: the thread count, seeded model construction, resuming from a
/// checkpoint (identity and config checks, weights, optimizer and sampler state), and the
/// loop's bookkeeping (metrics file beside the checkpoint, progress line, checkpoint cadence).
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <torch/nn/module.h>
#include <torch/optim/adamw.h>
#include <torch/optim/optimizer.h>
#include <torch/utils.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/progress.h"

namespace trajcat::nn {

/// Sets libtorch's intra-op threads to `threads`, or to every core for 0; returns the count.
int set_training_threads(int threads);

/// The metrics file of a checkpoint: "dir/name.metrics.jsonl" beside "dir/name.ckpt".
std::string metrics_path_for(const std::string& checkpoint);

/// The lock under which models are seeded and built (see build_seeded).
std::mutex& seeding_mutex();
/// `build()` right after torch::manual_seed(seed), under one process-wide lock: parameter
/// initialization draws from libtorch's global generator, so models built on several threads
/// at once (ranks as threads, parallel experiment cells) start as if each were alone.
template <class Build>
auto build_seeded(uint64_t seed, Build&& build) {
  std::lock_guard<std::mutex> lock(seeding_mutex());
  torch::manual_seed(seed);
  return build();
}

/// The options every trainer has (the schedule, seed, threads and the run's bookkeeping), listed
/// once for the trainers' visit_fields (core/field_list.h): steps, batch, lr, lr_min, warmup,
/// weight_decay, grad_clip, seed, threads, resume, checkpoint_every, stop_at, quiet.
template <class Options, class Fields>
void visit_common_training_fields(Options& o, Fields& f) {
  f("steps", o.steps);
  f("batch", o.batch);
  f("lr", o.lr);
  f("lr_min", o.lr_min);
  f("warmup", o.warmup);
  f("weight_decay", o.weight_decay);
  f("grad_clip", o.grad_clip);
  f("seed", o.seed);
  f("threads", o.threads);
  f("resume", o.resume);
  f("checkpoint_every", o.checkpoint_every);
  f("stop_at", o.stop_at);
  f("quiet", o.quiet);
}

/// Sets the learning rate of every parameter group of an AdamW optimizer.
void set_learning_rate(torch::optim::AdamW& optimizer, double lr);

/// Drops every parameter's gradient (undefined, as Python's zero_grad(set_to_none=True)), so the
/// next backward writes fresh gradients: libtorch 1.13's Optimizer::zero_grad zero-fills them and
/// backward then adds into the zeros, two passes over every parameter per step. Distributed runs
/// give a parameter that got no gradient a zero one when they sum (nn::Distributed).
void clear_gradients(torch::optim::Optimizer& optimizer);

/// Copies every named parameter of `from` into `to` (same architecture; no autograd).
void copy_parameters(const torch::nn::Module& from, torch::nn::Module& to);

/// The decay of an exponential moving average of weights after `updates` updates:
/// min(decay, (1 + updates) / (10 + updates)), so the average follows the weights closely early
/// in a run (when they move fast) and settles at `decay` later. decay ∈ [0, 1).
double average_decay(double decay, int64_t updates);

/// One step of an exponential moving average of weights: every named parameter of `average`
/// becomes decay · average + (1 − decay) · the same parameter of `model` (same architecture;
/// no autograd). Throws trajcat::Error when a parameter is missing or has another shape.
void update_parameter_average(const torch::nn::Module& model, torch::nn::Module& average,
                              double decay);

/// What --resume continues from: the step and the batch sampler's state.
struct ResumePoint {
  int64_t step = 0;
  std::string sampler_state;
};

/// Checks that the checkpoint at `path`, with training section `training` and model config
/// `recorded_config`, was written by a run with this `identity` and `config`; throws
/// trajcat::Error naming the file, the identity keys that differ (recorded and requested value
/// of each) and what to do otherwise, or when the section lacks the step or sampler state. Returns
/// where the run continues.
ResumePoint check_resume(const std::string& path, const nlohmann::json& training,
                         const nlohmann::json& identity, const nlohmann::json& recorded_config,
                         const nlohmann::json& config);

/// Loads optimizer state archive bytes saved in the checkpoint at `path`; throws
/// trajcat::Error when there are none (the checkpoint cannot be resumed) or they do not match.
void load_optimizer_state(const std::optional<std::string>& state,
                          torch::optim::Optimizer& optimizer, const std::string& path);

/// The bookkeeping around one run's steps: rank 0's metrics file beside the checkpoint (a
/// resumed run first drops the lines it is about to replay, so the file holds one line per
/// step), the progress line, and when to write a checkpoint.
class TrainingLoop {
 public:
  struct Options {
    std::string label;       ///< progress line label, e.g. "train-tokenizer"
    std::string checkpoint;  ///< the run's checkpoint path (metrics beside it)
    int64_t steps = 0;       ///< the schedule's total steps
    int64_t stop_at = 0;     ///< stop after this step as if interrupted (0 = at steps)
    int64_t checkpoint_every = 0;
    bool resume = false;
    int64_t start_step = 0;  ///< the step the run resumes from (0 = fresh)
    bool quiet = false;      ///< no progress line
    bool writes = true;      ///< this rank writes the metrics (rank 0 of a group)
  };
  explicit TrainingLoop(Options options);

  /// The step this run stops after: min(stop_at, steps), or steps.
  int64_t last() const { return last_; }
  /// Whether the checkpoint is written after `step` (every checkpoint_every steps and last).
  bool checkpoint_due(int64_t step) const;
  /// Appends `record` to the metrics file (this rank writes) and shows `shown` on the progress
  /// line.
  void log(int64_t step, const nlohmann::json& record,
           const std::vector<std::pair<std::string, double>>& shown);
  /// Ends the progress line.
  void finish();
  const std::string& metrics_path() const { return metrics_path_; }

 private:
  Options options_;
  int64_t last_;
  std::string metrics_path_;
  std::optional<JsonlWriter> metrics_;
  ProgressLine progress_;
};

}  // namespace trajcat::nn
