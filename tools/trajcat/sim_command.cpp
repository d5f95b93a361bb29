// trajcat sim: the MuJoCo manipulation suite (tasks, collect, replay, render, expert-eval).
// trajcat sim tasks: every task with its description, limit and observation streams.

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "sim_commands.h"
#include "trajcat/sim/env.h"

namespace trajcat::cli {

void SimFlags::add_to(CLI::App& command) {
  command.add_option("--v-max", v_max, "controller: linear speed limit (m/s) per axis")
      ->capture_default_str();
  command.add_option("--w-max", w_max, "controller: angular speed limit (rad/s) per axis")
      ->capture_default_str();
  command
      .add_option("--reference-rate", reference_rate,
                  "controller: f_ref (Hz); an arm action of 1 moves v_max / f_ref m (w_max / f_ref "
                  "rad) per step")
      ->capture_default_str();
  command.add_flag("--no-variability", no_variability,
                   "expert: nominal speeds, no noise, pauses or misses");
  command.add_option("--speed-scale", speed_scale, "expert: multiply every speed (≤ 1.3)")
      ->capture_default_str();
}

sim::ControllerConfig SimFlags::controller() const {
  sim::ControllerConfig c;
  c.max_linear_speed = v_max;
  c.max_angular_speed = w_max;
  c.reference_rate = reference_rate;
  return c;
}

sim::ExpertConfig SimFlags::expert() const {
  sim::ExpertConfig e;
  e.variability = !no_variability;
  e.speed_scale = speed_scale;
  return e;
}

void add_sim_tasks_command(CLI::App& sim) {
  auto json_out = std::make_shared<bool>(false);
  CLI::App* cmd = sim.add_subcommand("tasks", "List the tasks with their descriptions");
  cmd->add_flag("--json", *json_out, "print JSON");
  cmd->callback([json_out] {
    nlohmann::json all = nlohmann::json::array();
    for (const std::string& name : sim::task_names()) {
      sim::Env env(name);
      sim::Observation obs = env.reset(0);
      nlohmann::json streams = nlohmann::json::object();
      std::string text;
      for (const auto& [stream, values] : obs) {
        streams[stream] = values.size();
        text += fmt::format("{}{}[{}]", text.empty() ? "" : " ", stream, values.size());
      }
      const sim::TaskInfo& info = env.task().info();
      if (*json_out) {
        all.push_back({{"name", name},
                       {"description", info.description},
                       {"time_limit_s", info.time_limit_s},
                       {"camera", info.camera},
                       {"state_dim", env.state_dim()},
                       {"observations", streams},
                       {"cameras", env.camera_names()}});
      } else {
        fmt::print("{:<11} {:>4g} s  {}\n{:<19}obs: {}; state {}\n{:<19}cameras: {}\n", name,
                   info.time_limit_s, info.description, "", text, env.state_dim(), "",
                   fmt::format("{}", fmt::join(env.camera_names(), " ")));
      }
    }
    if (*json_out) fmt::print("{}\n", all.dump(2));
  });
}

void add_sim_command(CLI::App& app) {
  CLI::App* sim = app.add_subcommand(
      "sim", "MuJoCo manipulation suite: tasks, expert demonstrations, replay, rendering");
  sim->require_subcommand(1);
  add_sim_tasks_command(*sim);
  add_sim_collect_command(*sim);
  add_sim_replay_command(*sim);
  add_sim_render_command(*sim);
  add_sim_expert_eval_command(*sim);
}

}  // namespace trajcat::cli
