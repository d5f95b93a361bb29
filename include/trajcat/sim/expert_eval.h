#pragma once
/// The expert success table: every (task, rate) cell runs the scripted expert on a range of
/// seeds and counts successes. Cells run in parallel on worker threads (one Env per cell).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/sim/env.h"
#include "trajcat/sim/expert.h"

namespace trajcat::sim {

struct ExpertEvalOptions {
  std::vector<std::string> tasks;  ///< task names
  std::vector<double> rates;       ///< control rates (Hz)
  int seeds = 100;                 ///< seeds first_seed … first_seed + seeds - 1 per cell
  uint64_t first_seed = 0;
  int threads = 1;  ///< worker threads (≥ 1)
  ControllerConfig controller;
  ExpertConfig expert;
};

struct ExpertEvalCell {
  std::string task;
  double fs = 0;
  int seeds = 0;
  int successes = 0;
  double mean_duration_s = 0;  ///< mean simulated duration of the successful episodes
  double wall_s = 0;           ///< wall-clock time spent on the cell
  std::vector<uint64_t> failed_seeds;

  double rate() const { return seeds > 0 ? static_cast<double>(successes) / seeds : 0.0; }
};

/// Called from worker threads after each finished cell (done, total); may be empty.
using EvalProgress = std::function<void(const ExpertEvalCell&, int done, int total)>;

/// Runs every cell; the result is ordered task-major in the order given. Throws trajcat::Error
/// for an unknown task or bad rate (before any work starts).
std::vector<ExpertEvalCell> evaluate_experts(const ExpertEvalOptions& options,
                                             const EvalProgress& progress = {});

/// A markdown table: one row per task, one column per rate, "successes/seeds (percent)".
std::string expert_table_markdown(const std::vector<ExpertEvalCell>& cells);

nlohmann::json to_json(const std::vector<ExpertEvalCell>& cells);

}  // namespace trajcat::sim
