#pragma once
/// Collecting scripted-expert demonstrations (`trajcat sim collect`, the freq-sweep
/// experiment): successful episodes from consecutive seeds, as a data::Dataset ready for
/// data::save_dataset (robomimic HDF5 layout, rollout.h).
#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/data/episode.h"
#include "trajcat/sim/controller.h"
#include "trajcat/sim/expert.h"

namespace trajcat::sim {

struct CollectOptions {
  std::string task;
  double fs = 20.0;
  int episodes = 10;
  uint64_t seed = 0;           ///< attempt i uses seed + i
  bool keep_failures = false;  ///< keep episodes the expert failed
  int max_attempts = 0;        ///< 0 = 2 · episodes + 10
  double time_limit_s = 0.0;   ///< 0 = the task's
  ControllerConfig controller;
  std::vector<std::string> cameras;  ///< record these cameras' frames (EnvConfig::cameras)
  int image_size = 84;               ///< square frame size in pixels
  ExpertConfig expert;
  std::string source;  ///< recorded as each episode's source (the output path)
  bool quiet = false;
};

struct CollectResult {
  data::Dataset dataset;
  int attempts = 0;
  int failed = 0;
  uint64_t last_seed = 0;
  double mean_duration_s = 0;
};

/// Runs the expert until `episodes` demonstrations are kept. Throws trajcat::Error when
/// max_attempts runs out first (the seeds tried are named).
CollectResult collect_demonstrations(const CollectOptions& options);

}  // namespace trajcat::sim
