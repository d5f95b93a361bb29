#pragma once
/// Hyperparameters of a flow-matching policy (DESIGN.md §5): the backbone, the representation
/// it predicts and the observation layout. Plain data with in-class defaults (the `base`
/// preset), serialized to / from JSON so it travels inside every policy checkpoint.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "trajcat/policy/flow_matching.h"

namespace trajcat::policy {

/// One low-dimensional observation stream the policy reads, e.g. {"eef_pos", 3}.
struct ObsStream {
  std::string name;
  int64_t dim = 0;
};

/// One camera the policy sees: its frames' stream name (Episode::images key, and the
/// ObservationMap key at run time, e.g. "agentview_image") and frame shape [H, W, C].
struct CameraStream {
  std::string name;
  int64_t height = 0;
  int64_t width = 0;
  int64_t channels = 3;
};

struct PolicyConfig {
  /// What the policy predicts: "cat" (the K×D_z latents of a frozen CAT tokenizer), "raw" (the
  /// normalized N×D action chunk), "codec" (the R×C code of a continuous ActionCodec) — by flow
  /// matching — or "fast" / "vq" (the token stream of a discrete codec, by an autoregressive
  /// head: next-token prediction, a stop token, greedy or sampled decoding).
  std::string representation = "raw";
  std::vector<ObsStream> obs;  ///< streams, in token order (one token each)
  /// Cameras, one token each after the streams (a CNN with spatial softmax per camera,
  /// image_encoder.h). Empty for a state-based policy; checkpoints from before it read empty.
  std::vector<CameraStream> cameras;
  /// The square crop the image encoders see (pixels): random in training, centred at run time.
  /// 0 = the whole frame. Must fit every camera.
  int64_t image_crop = 0;
  int64_t image_features = 32;     ///< the encoders' channel width (conv layers, keypoints / 2)
  std::vector<std::string> tasks;  ///< task names (index = task embedding id)
  int64_t action_dim = 0;          ///< D
  int64_t target_tokens = 0;       ///< K (cat), N at the training rate (raw), or for fast / vq the
                                   ///< longest token stream with its stop token
  int64_t target_dim = 0;          ///< D_z (cat), D (raw), 1 (fast / vq: one token id per position)
  /// fast / vq: the codec's token ids 0 .. vocab_size − 1 (the head adds a stop and a start
  /// token); 0 for flow-matching policies. Checkpoints from before it read 0.
  int64_t vocab_size = 0;
  /// fast / vq decoding: 0 = greedy (the most likely token), > 0 = sampled from the softmax at
  /// this temperature with the policy's generator. Checkpoints from before it read 0.
  double temperature = 0.0;
  /// fast / vq decoding constrained to well-formed streams (TargetRepresentation::
  /// mask_next_token): no undecodable prediction, at the price of steering the head. Off by
  /// default (π0-FAST decodes unconstrained). Checkpoints from before it read false.
  bool constrained_decoding = false;
  double window_s = 1.0;      ///< real-time window of one predicted chunk (s)
  std::vector<double> rates;  ///< control rates seen in training (Hz)
  int64_t d_model = 128;      ///< backbone width; divisible by heads
  int64_t heads = 4;
  int64_t layers = 4;
  int64_t ffn_mult = 4;
  FlowMatchingOptions flow;  ///< τ distribution and Euler steps at inference

  /// "tiny" (tests: d = 32, 2 layers, 2 heads), "small" (CPU experiments: d = 64, 3 layers,
  /// 4 heads) or "base" (d = 128, 4 layers, 4 heads). Throws trajcat::Error otherwise.
  static PolicyConfig preset(const std::string& name);
  /// Throws trajcat::Error naming the field on impossible values.
  void validate() const;
  int64_t obs_dim() const;  ///< sum of the streams' dims
  /// Edge of the square an encoder sees: image_crop, or the frame's own when 0 (then square).
  int64_t crop_of(const CameraStream& camera) const;
  /// Width of one model input row: obs_dim() normalized values, then per camera its
  /// crop × crop × C pixels scaled to [0, 1] (row-major HWC), in cameras order.
  int64_t input_dim() const;
  /// True for "fast" and "vq": an autoregressive token head instead of flow matching.
  bool autoregressive() const { return representation == "fast" || representation == "vq"; }
  /// Index of `task` in tasks; "" with a single task gives 0. Throws trajcat::Error otherwise.
  int64_t task_index(const std::string& task) const;
  nlohmann::json to_json() const;
  static PolicyConfig from_json(const nlohmann::json& json);
};

}  // namespace trajcat::policy
