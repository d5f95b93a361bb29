#pragma once
/// Episode and Dataset: the data model every reader produces and every consumer takes
/// (DESIGN.md §4). Data flows reader → Episode → resample/normalize → chunk sampler → codec.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "trajcat/data/array.h"
#include "trajcat/data/image_stream.h"

namespace trajcat::data {

/// How an action dimension behaves over time; decides how it is resampled and padded.
enum class ActionKind {
  kAbsolute,  ///< a target position/angle: interpolated linearly, padded by repeating the last
  kDelta,     ///< a per-step increment: integrated, interpolated, re-differenced; padded with 0
  kGripper,   ///< binary-ish open/close command: zero-order hold
};

const char* to_string(ActionKind kind);
/// Parses "absolute" | "delta" | "gripper"; throws trajcat::Error otherwise.
ActionKind parse_action_kind(const std::string& text);

/// One demonstration.
struct Episode {
  Array2f actions;                              ///< [T, D] float32
  std::map<std::string, Array2f> observations;  ///< name → [T, k] float32, same T as actions
  /// Camera frames: name → [T, H, W, C] uint8, same T as actions. Names are the recording's
  /// (robomimic's "agentview_image"; the zarr/LeRobot key otherwise).
  std::map<std::string, ImageStream> images;
  double fs = 0.0;                              ///< control rate in Hz (> 0)
  std::vector<ActionKind> action_kinds;         ///< size D; empty means all absolute
  std::vector<std::string> action_names;        ///< size D or empty
  std::string task;                             ///< task description / name, may be empty
  std::string source;                           ///< file the episode came from
  int64_t index = 0;                            ///< episode index in its source
  std::map<std::string, std::string> metadata;  ///< free-form (e.g. env_args JSON, demo name)
  /// [T] seconds, finite and strictly increasing, or empty: step t at t / fs. Irregular logs
  /// only; fs is then their nominal rate (data/timestamps.h says how readers set both).
  std::vector<double> timestamps;

  int64_t num_frames() const { return actions.rows; }
  int64_t action_dim() const { return actions.cols; }
  /// T / fs: with timestamps, the span t_{T−1} − t_0 plus one nominal step.
  double duration_s() const;
  bool has_timestamps() const { return !timestamps.empty(); }
  /// Seconds of step t after step 0: timestamps[t] − timestamps[0], else t / fs.
  double time_of(int64_t t) const;
  /// Kind of dimension d (absolute when action_kinds is empty).
  ActionKind kind(int64_t d) const;

  /// Human-readable location used in error messages: "<source> episode <index>".
  std::string where() const;

  /// Checks the invariants and throws trajcat::Error naming the episode and the step/field:
  /// fs > 0 and finite, T ≥ 1, D ≥ 1, values.size() == T·D, action_kinds/names empty or size D,
  /// every observation stream and image stream has T rows (images: shape and buffer checked
  /// too), timestamps empty or T finite strictly increasing
  /// seconds (first bad step named), no NaN/Inf in the actions (first bad step and dim named).
  /// With require_rate = false, fs = 0 ("unknown") is accepted; with check_finite = false,
  /// NaN/Inf values are left for the caller to report (trajcat inspect counts them).
  void validate(bool require_rate = true, bool check_finite = true) const;
};

/// Frames [begin, end) of `episode`: actions, observation and image streams and timestamps cut to
/// those rows, everything else (rate, kinds, names, task, source, index, metadata) copied. A delta
/// dimension keeps its per-step increments, so the slice moves exactly as the frames did.
/// end = -1 means the last frame. Throws trajcat::Error naming the episode unless
/// 0 ≤ begin < end ≤ T.
Episode slice_frames(const Episode& episode, int64_t begin, int64_t end = -1);

/// A collection of episodes; episodes may differ in rate (mixed-rate training sets).
struct Dataset {
  std::vector<Episode> episodes;
  std::string format;  ///< detected format name, e.g. "lerobot-v2.1", "robomimic-hdf5"
  std::string source;  ///< path it was read from

  int64_t num_frames() const;
  /// Common action dimension; throws trajcat::Error naming the first episode that disagrees.
  int64_t action_dim() const;
  /// Distinct rates present (sorted).
  std::vector<double> rates() const;
  /// validate() on every episode plus consistent action dimension.
  void validate(bool require_rate = true, bool check_finite = true) const;
};

}  // namespace trajcat::data
