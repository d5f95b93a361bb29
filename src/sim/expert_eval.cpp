#include "trajcat/sim/expert_eval.h"

#include <algorithm>
#include <chrono>
#include <mutex>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/error.h"
#include "trajcat/core/parallel_jobs.h"
#include "trajcat/sim/rollout.h"

namespace trajcat::sim {
namespace {

ExpertEvalCell run_cell(const ExpertEvalOptions& options, const std::string& task, double fs) {
  const auto start = std::chrono::steady_clock::now();
  EnvConfig config;
  config.fs = fs;
  config.controller = options.controller;
  Env env(task, config);
  std::unique_ptr<Expert> expert = make_expert(task, fs, options.controller, options.expert);
  ExpertEvalCell cell;
  cell.task = task;
  cell.fs = fs;
  cell.seeds = options.seeds;
  double duration = 0;
  for (int i = 0; i < options.seeds; ++i) {
    const uint64_t seed = options.first_seed + static_cast<uint64_t>(i);
    Rollout r = run_expert_episode(env, *expert, seed);
    if (r.success) {
      ++cell.successes;
      duration += r.duration_s;
    } else {
      cell.failed_seeds.push_back(seed);
    }
  }
  cell.mean_duration_s = cell.successes > 0 ? duration / cell.successes : 0.0;
  cell.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return cell;
}

}  // namespace

std::vector<ExpertEvalCell> evaluate_experts(const ExpertEvalOptions& options,
                                             const EvalProgress& progress) {
  TRAJCAT_CHECK(!options.tasks.empty() && !options.rates.empty(),
                "expert evaluation needs at least one task and one rate");
  TRAJCAT_CHECK(options.seeds > 0, "expert evaluation: --seeds {} must be positive", options.seeds);
  const std::vector<std::string> known = task_names();
  for (const std::string& t : options.tasks) {
    TRAJCAT_CHECK(std::find(known.begin(), known.end(), t) != known.end(),
                  "unknown task '{}': expected one of {}", t, fmt::join(known, ", "));
  }
  for (double fs : options.rates) substeps_for_rate(fs);  // validates every rate up front

  struct Job {
    std::string task;
    double fs;
  };
  std::vector<Job> jobs;
  for (const std::string& t : options.tasks) {
    for (double fs : options.rates) jobs.push_back({t, fs});
  }
  std::vector<ExpertEvalCell> cells(jobs.size());
  std::mutex mutex;
  int done = 0;
  run_jobs(jobs.size(), std::max(1, options.threads), [&](size_t j) {
    cells[j] = run_cell(options, jobs[j].task, jobs[j].fs);
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (progress) progress(cells[j], done, static_cast<int>(jobs.size()));
  });
  return cells;
}

std::string expert_table_markdown(const std::vector<ExpertEvalCell>& cells) {
  std::vector<std::string> tasks;
  std::vector<double> rates;
  for (const ExpertEvalCell& c : cells) {
    if (std::find(tasks.begin(), tasks.end(), c.task) == tasks.end()) tasks.push_back(c.task);
    if (std::find(rates.begin(), rates.end(), c.fs) == rates.end()) rates.push_back(c.fs);
  }
  std::string out = "| task |";
  std::string rule = "|---|";
  for (double fs : rates) {
    out += fmt::format(" {:g} Hz |", fs);
    rule += "---|";
  }
  out += " mean episode (s) |\n" + rule + "---|\n";
  for (const std::string& t : tasks) {
    out += "| " + t + " |";
    double duration = 0;
    int n = 0;
    for (double fs : rates) {
      auto it = std::find_if(cells.begin(), cells.end(),
                             [&](const ExpertEvalCell& c) { return c.task == t && c.fs == fs; });
      if (it == cells.end()) {
        out += " – |";
        continue;
      }
      out += fmt::format(" {}/{} ({:.0f}%) |", it->successes, it->seeds, 100.0 * it->rate());
      duration += it->mean_duration_s;
      ++n;
    }
    out += fmt::format(" {:.1f} |\n", n > 0 ? duration / n : 0.0);
  }
  return out;
}

nlohmann::json to_json(const std::vector<ExpertEvalCell>& cells) {
  nlohmann::json out = nlohmann::json::array();
  for (const ExpertEvalCell& c : cells) {
    out.push_back({{"task", c.task},
                   {"fs", c.fs},
                   {"seeds", c.seeds},
                   {"successes", c.successes},
                   {"success_rate", c.rate()},
                   {"mean_duration_s", c.mean_duration_s},
                   {"wall_s", c.wall_s},
                   {"failed_seeds", c.failed_seeds}});
  }
  return out;
}

}  // namespace trajcat::sim
