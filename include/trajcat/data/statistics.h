#pragma once
/// Summary statistics of a dataset's actions, as `trajcat inspect` reports them.

#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/data/episode.h"

namespace trajcat::data {

/// Statistics of one action dimension over all frames of all episodes. Non-finite values are
/// counted and excluded from min/max/mean/std (population std, computed in double).
struct DimensionStats {
  double min = 0.0;
  double max = 0.0;
  double mean = 0.0;
  double std = 0.0;
  int64_t nonfinite = 0;
};

struct DatasetStats {
  std::string format;
  int64_t episodes = 0;
  int64_t frames = 0;
  int64_t min_episode_frames = 0;
  int64_t max_episode_frames = 0;
  double total_duration_s = 0.0;  ///< sum of T/fs over episodes with a known rate
  std::vector<double> rates;      ///< distinct rates in Hz (0 = unknown)
  int64_t action_dim = 0;
  std::vector<std::string> action_names;  ///< from the first episode, may be empty
  std::vector<std::string> action_kinds;  ///< "absolute" | "delta" | "gripper" per dimension
  std::vector<DimensionStats> action;     ///< per dimension, size action_dim
  std::vector<std::pair<std::string, int64_t>> observations;  ///< stream name → width
  /// Camera streams of the first episode: name → frame shape {H, W, C}.
  std::vector<std::pair<std::string, std::vector<int64_t>>> images;
  /// Mean pixel value per image stream over every frame of every episode (0..255): a black or
  /// saturated camera shows at a glance. Same order as `images`.
  std::vector<double> image_mean;
  int64_t nonfinite = 0;        ///< NaN/Inf action values in total
  std::string first_nonfinite;  ///< "<episode> step t dimension d" of the first one, or ""
  /// Episodes with (irregular) per-step timestamps; the others step uniformly at 1 / fs.
  int64_t timestamped_episodes = 0;
  double min_step_s = 0.0;     ///< shortest step over the timestamped episodes (seconds)
  double max_step_s = 0.0;     ///< longest step over the timestamped episodes
  double median_step_s = 0.0;  ///< median over those episodes' medians
};

/// Throws trajcat::Error when the dataset is empty or action dimensions disagree.
DatasetStats compute_stats(const Dataset& dataset);

}  // namespace trajcat::data
