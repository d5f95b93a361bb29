// trajcat sim collect: scripted-expert demonstrations at any control rate, written as
// robomimic HDF5 through the data layer (obs streams, actions, rewards, dones, states).

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "sim_commands.h"
#include "trajcat/core/error.h"
#include "trajcat/core/progress.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/rollout.h"

namespace trajcat::cli {
namespace {

struct CollectArgs {
  std::string task;
  double fs = 20.0;
  int episodes = 10;
  uint64_t seed = 0;
  std::string out;
  bool keep_failures = false;
  int max_attempts = 0;
  double time_limit = 0.0;
  SimFlags sim;
};

void run(const CollectArgs& a) {
  TRAJCAT_CHECK(a.episodes > 0, "--episodes {}: expected at least 1", a.episodes);
  data::check_output_path(a.out);
  sim::EnvConfig config;
  config.fs = a.fs;
  config.controller = a.sim.controller();
  config.time_limit_s = a.time_limit;
  sim::Env env(a.task, config);
  std::unique_ptr<sim::Expert> expert =
      sim::make_expert(a.task, a.fs, config.controller, a.sim.expert());
  const int max_attempts = a.max_attempts > 0 ? a.max_attempts : 2 * a.episodes + 10;

  data::Dataset dataset;
  dataset.format = "robomimic-hdf5";
  dataset.source = a.out;
  ProgressLine progress(fmt::format("collect {} @ {:g} Hz", a.task, a.fs), a.episodes);
  int failed = 0;
  int attempts = 0;
  double duration = 0;
  uint64_t seed = a.seed;
  while (static_cast<int>(dataset.episodes.size()) < a.episodes) {
    TRAJCAT_CHECK(attempts < max_attempts,
                  "collect: only {} of {} demonstrations succeeded in {} attempts (seeds {}..{}); "
                  "raise --max-attempts or use --keep-failures",
                  dataset.episodes.size(), a.episodes, attempts, a.seed, seed - 1);
    ++attempts;
    sim::Rollout r = sim::record_expert_episode(env, *expert, seed++);
    if (!r.success) ++failed;
    if (r.success || a.keep_failures) {
      r.episode.index = static_cast<int64_t>(dataset.episodes.size());
      r.episode.source = a.out;
      duration += r.duration_s;
      dataset.episodes.push_back(std::move(r.episode));
    }
    progress.update(
        static_cast<int64_t>(dataset.episodes.size()),
        {{"failed", failed}, {"mean_s", duration / std::max<size_t>(1, dataset.episodes.size())}});
  }
  progress.finish();
  data::save_dataset(dataset, a.out);
  fmt::print(
      "wrote {} demonstrations of '{}' at {:g} Hz ({} frames, {:.1f} s mean, seeds {}..{}, "
      "{} failed) → {}\n",
      dataset.episodes.size(), a.task, a.fs, dataset.num_frames(),
      duration / static_cast<double>(dataset.episodes.size()), a.seed, seed - 1, failed, a.out);
}

}  // namespace

void add_sim_collect_command(CLI::App& sim) {
  auto a = std::make_shared<CollectArgs>();
  CLI::App* cmd =
      sim.add_subcommand("collect", "Record scripted-expert demonstrations as robomimic HDF5");
  cmd->add_option("--task", a->task, "task name (trajcat sim tasks)")->required();
  cmd->add_option("--fs", a->fs, "control rate in Hz")->capture_default_str();
  cmd->add_option("--episodes", a->episodes, "number of demonstrations")->capture_default_str();
  cmd->add_option("--seed", a->seed, "first seed; attempt i uses seed + i")->capture_default_str();
  cmd->add_option("--out", a->out, "output .hdf5 (written atomically)")->required();
  cmd->add_flag("--keep-failures", a->keep_failures,
                "keep episodes the expert failed (default: skip them, try the next seed)");
  cmd->add_option("--max-attempts", a->max_attempts,
                  "give up after this many episodes (default 2 · episodes + 10)");
  cmd->add_option("--time-limit", a->time_limit, "episode limit in s (default: the task's)");
  a->sim.add_to(*cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
