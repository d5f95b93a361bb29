// trajcat experiment freq-sweep: the frequency experiment (eval/freq_sweep.h) — demonstrations
// at every rate, one shared CAT, a cat and a raw policy per task and rate, closed-loop
// evaluation, Table-3-shaped report.

#include <memory>

#include <fmt/format.h>

#include "commands.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/eval/freq_sweep.h"

namespace trajcat::cli {

void add_experiment_command(CLI::App& app) {
  CLI::App* experiment = app.add_subcommand("experiment", "Run an experiment end to end");
  experiment->require_subcommand(1);
  auto o = std::make_shared<eval::FreqSweepOptions>();
  auto tasks = std::make_shared<std::string>("lift,stack,peg-insert");
  auto rates = std::make_shared<std::string>("10,16.7,25,50");
  auto methods = std::make_shared<std::string>("cat,raw");
  CLI::App* cmd = experiment->add_subcommand(
      "freq-sweep",
      "Collect demos at several rates, train one CAT and a cat/raw policy per task and rate, "
      "evaluate in closed loop, write a Table-3-style report (resumable)");
  cmd->add_option("--tasks", *tasks, "tasks, comma-separated")
      ->capture_default_str()
      ->check(name_list());
  cmd->add_option("--fs", *rates, "control rates in Hz, comma-separated")
      ->capture_default_str()
      ->check(rate_list());
  cmd->add_option("--methods", *methods,
                  "representations: cat, raw (flow matching), fast, vq (autoregressive head)")
      ->capture_default_str()
      ->check(name_list());
  cmd->add_option("--demos", o->demos, "demonstrations per task and rate")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--episodes", o->episodes,
                  "evaluation episodes per policy (the same scenes for every policy)")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--train-seeds", o->train_seeds,
                  "policies per task, rate and method (training seeds seed, seed+1, ...)")
      ->capture_default_str()
      ->check(count(1, 1000));
  cmd->add_option("--bootstrap", o->bootstrap, "bootstrap resamples for the report's intervals")
      ->capture_default_str()
      ->check(count(100, 10000000));
  cmd->add_option("--out", o->out, "output directory (rerun to resume)")->required();
  cmd->add_option("--seed", o->seed, "seed for demos, training and evaluation")
      ->capture_default_str();
  cmd->add_option("--cat-preset", o->cat_preset, "tokenizer preset")->capture_default_str();
  cmd->add_option("--cat-steps", o->cat_steps, "tokenizer steps")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--cat-batch", o->cat_batch, "tokenizer batch")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--cat-lr", o->cat_lr, "tokenizer peak learning rate")->capture_default_str();
  cmd->add_option("--vq-steps", o->vq_steps, "steps of the shared VQ codec (0 = its default)")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--policy-preset", o->policy_preset, "policy preset: tiny | small | base")
      ->capture_default_str();
  cmd->add_option("--policy-steps", o->policy_steps, "steps per policy")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--policy-batch", o->policy_batch, "batch per policy")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--policy-lr", o->policy_lr, "policy peak learning rate")->capture_default_str();
  cmd->add_option("--threads", o->threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  cmd->add_option("--jobs", o->jobs,
                  "cells trained and evaluated at once, one thread each (results do not change)")
      ->capture_default_str()
      ->check(count(1, kMaxThreads));
  cmd->add_flag("--quiet", o->quiet, "no progress output");
  cmd->callback([o, tasks, rates, methods] {
    check_output_directory("--out", o->out, {});
    o->tasks = parse_string_list(*tasks);
    o->rates = parse_number_list(*rates, "--fs");
    o->methods = parse_string_list(*methods);
    eval::FreqSweepResult r = eval::run_freq_sweep(*o);
    fmt::print("freq-sweep: {} policies → {}, {}, {}, {} (commands: {})\n", r.cells.size(),
               r.table_path, r.csv_path, r.summary_path, r.plot_path, r.log_path);
    for (const auto& t : r.statistics.tests) {
      fmt::print("{} {}: {:+.1f} points ({:+.1f} to {:+.1f}): {}\n", t.hypothesis, t.task,
                 100 * t.estimate, 100 * t.ci.low, 100 * t.ci.high, t.verdict);
    }
  });
}

}  // namespace trajcat::cli
