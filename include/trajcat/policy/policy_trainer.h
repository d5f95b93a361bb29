#pragma once
/// Training a flow-matching policy (stage 2): `trajcat train-policy` is a thin layer over this.
///
/// Data: demonstrations with observations (robomimic HDF5 from `trajcat sim collect`, or any
/// format with observation streams; with `cameras`, their image streams too, randomly cropped
/// per example), the `episodes` selection, native rates. Each training
/// example is one window: the observation at its first step and the chunk of N =
/// round(fs · window_s) actions from there (padded past the episode end; padded steps carry no
/// loss for "raw"). Observations are standardized (mean/std per value, fitted on the training
/// frames); the representation (policy/target_representation.h) turns chunks into targets.
/// Optimization: AdamW, linear warmup then cosine decay lr → lr_min, gradient clipping; loss =
/// masked MSE between the predicted velocity and u = ε − x at x_τ (policy/flow_matching.h), the
/// noise and τ drawn from a generator seeded by (seed, step) so a resumed run draws the same.
/// Every `checkpoint_every` steps and at the end: an atomic, checksummed checkpoint at `out`
/// (config, normalizers, representation, model, optimizer, sampler state, step); metrics go to
/// `<out stem>.metrics.jsonl`. `resume` continues from `out` and gives the same parameters as
/// training straight through (same threads).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace trajcat::nn {
class Distributed;
}

namespace trajcat::policy {

struct PolicyTrainOptions {
  std::vector<std::string> data;  ///< demonstration files
  std::string out = "policy.ckpt";
  std::string representation = "raw";  ///< "raw", "cat", "codec", "fast" or "vq"
  std::string tokenizer;               ///< CAT checkpoint (representation "cat")
  /// Codec file (ActionCodec::save): continuous for "codec", a fitted fast / vq codec for those.
  std::string codec;
  std::string preset = "small";
  /// observation streams (empty = default_obs_streams; with cameras, proprioceptive_streams)
  std::vector<std::string> obs;
  /// Cameras the policy sees (image streams or camera names, camera_input.h select_cameras);
  /// empty = a state-based policy.
  std::vector<std::string> cameras;
  int64_t image_crop = -1;      ///< random-crop edge (px); -1 = 90 % of the frame, 0 = no crop
  int64_t image_features = 32;  ///< image encoder width (image_encoder.h)
  /// Pretrained encoders: a policy checkpoint whose cameras of the same names (same crop and
  /// width) give each camera's encoder its starting weights ("" = trained from scratch).
  std::string init_encoders;
  std::string episodes;  ///< selection, e.g. "0-39" ("" = all)
  double window_s = 1.0;
  int64_t steps = 3000;
  int64_t batch = 64;
  double lr = 3e-4;
  double lr_min = 3e-5;
  int64_t warmup = 100;
  double weight_decay = 1e-4;
  double grad_clip = 1.0;
  int64_t sample_steps = 10;  ///< Euler steps at inference (stored in the config)
  double temperature = 0.0;   ///< fast / vq decoding: 0 = greedy, > 0 = sampled (in the config)
  bool constrained_decoding = false;  ///< fast / vq: only well-formed streams (in the config)
  uint64_t seed = 0;
  int threads = 0;  ///< 0 = all cores
  /// Where the model trains: "cpu", "cuda" or "cuda:N" (nn/device.h). Not part of a run's
  /// identity: a run may resume on another device.
  std::string device = "cpu";
  bool resume = false;
  int64_t checkpoint_every = 500;
  int64_t stop_at = 0;  ///< stop after this step as if interrupted (0 = run to steps)
  bool quiet = false;
  /// Data-parallel group (nn/distributed.h); null = this process alone. `batch` is the global
  /// batch; each rank trains on its shard, rank 0 alone writes the checkpoint and metrics; the
  /// result equals one process with the same global batch up to float rounding. Not part of the
  /// checkpoint's identity: a run resumes at another world size.
  std::shared_ptr<nn::Distributed> distributed;

  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
  nlohmann::json to_json() const;
};

struct PolicyTrainResult {
  int64_t step = 0;
  double wall_s = 0;
  double final_loss = 0;  ///< mean loss over the last min(100, steps) steps
  std::string metrics_path;
};

PolicyTrainResult train_policy(const PolicyTrainOptions& options);

}  // namespace trajcat::policy
