// trajcat sim replay: re-applies every recorded action from the episode's first recorded
// state and reports how far the simulated states drift from the recorded ones, and whether
// the replay succeeds like the recording did.

#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flag_checks.h"
#include "sim_commands.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/rollout.h"

namespace trajcat::cli {
namespace {

struct ReplayArgs {
  std::string input;
  std::string episodes;
  bool json = false;
  double max_error = -1;
};

void run(const ReplayArgs& a) {
  data::LoadOptions options;
  options.require_rate = false;  // the environment description, not the rate, decides
  if (!a.episodes.empty()) options.episodes = data::EpisodeSelection::parse(a.episodes);
  data::Dataset dataset = data::load_dataset(a.input, options);
  std::map<std::string, std::unique_ptr<sim::Env>> envs;
  nlohmann::json rows = nlohmann::json::array();
  int exact = 0, success = 0, recorded = 0;
  double worst = 0;
  for (const data::Episode& e : dataset.episodes) {
    std::string task;
    sim::EnvConfig config = sim::env_config_from_episode(e, &task);
    // One environment per distinct description and rate (a resampled file replays at its rate).
    std::unique_ptr<sim::Env>& env =
        envs[fmt::format("{}@{}", e.metadata.at("env_args"), config.fs)];
    if (!env) env = std::make_unique<sim::Env>(task, config);
    sim::ReplayReport r = sim::replay_episode(*env, e);
    exact += r.first_divergent_step < 0;
    success += r.success;
    recorded += r.recorded_success;
    worst = std::max(worst, r.max_state_error);
    const std::string name = e.metadata.count("demo") ? e.metadata.at("demo") : e.where();
    rows.push_back({{"episode", name},
                    {"steps", r.steps},
                    {"max_state_error", r.max_state_error},
                    {"first_divergent_step", r.first_divergent_step},
                    {"success", r.success},
                    {"recorded_success", r.recorded_success}});
    if (!a.json) {
      fmt::print("{}: {} steps, max state error {:.3g}{}, success {} (recorded {})\n", name,
                 r.steps, r.max_state_error,
                 r.first_divergent_step < 0
                     ? " (bit-exact)"
                     : fmt::format(" (first divergence at step {})", r.first_divergent_step),
                 r.success ? "yes" : "no", r.recorded_success ? "yes" : "no");
    }
  }
  const int n = static_cast<int>(dataset.episodes.size());
  if (a.json) {
    fmt::print("{}\n", nlohmann::json({{"file", a.input},
                                       {"episodes", rows},
                                       {"exact", exact},
                                       {"success", success},
                                       {"recorded_success", recorded},
                                       {"max_state_error", worst}})
                           .dump(2));
  } else {
    fmt::print(
        "{} episodes: {} reproduced bit-exactly, max state error {:.3g}; success {}/{} "
        "(recorded {}/{})\n",
        n, exact, worst, success, n, recorded, n);
  }
  TRAJCAT_CHECK(a.max_error < 0 || worst <= a.max_error,
                "replay of '{}': max state error {:.3g} exceeds --max-error {:.3g}", a.input, worst,
                a.max_error);
}

}  // namespace

void add_sim_replay_command(CLI::App& sim) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* cmd = sim.add_subcommand(
      "replay", "Replay recorded actions from each recorded initial state; report divergence");
  cmd->add_option("input", a->input, "demonstrations .hdf5 from `trajcat sim collect`")->required();
  cmd->add_option("--episodes", a->episodes, "which episodes, e.g. 0-9 (default: all)")
      ->check(episode_list());
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->add_option("--max-error", a->max_error,
                  "fail (exit 1) when any state differs by more than this");
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
