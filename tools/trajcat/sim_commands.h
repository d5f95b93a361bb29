#pragma once
// The `trajcat sim` subcommands (one file each) and the flags they share.

#include <string>

#include <CLI/CLI.hpp>

#include "trajcat/sim/controller.h"
#include "trajcat/sim/expert.h"

namespace trajcat::cli {

/// Controller and expert flags shared by collect, render and expert-eval.
struct SimFlags {
  double v_max = sim::ControllerConfig{}.max_linear_speed;
  double w_max = sim::ControllerConfig{}.max_angular_speed;
  double reference_rate = sim::ControllerConfig{}.reference_rate;
  bool no_variability = false;
  double speed_scale = 1.0;

  void add_to(CLI::App& command);
  sim::ControllerConfig controller() const;
  sim::ExpertConfig expert() const;
};

void add_sim_tasks_command(CLI::App& sim);
void add_sim_collect_command(CLI::App& sim);
void add_sim_replay_command(CLI::App& sim);
void add_sim_render_command(CLI::App& sim);
void add_sim_expert_eval_command(CLI::App& sim);

}  // namespace trajcat::cli
