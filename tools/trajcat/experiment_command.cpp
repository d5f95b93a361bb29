// trajcat experiment freq-sweep: the frequency experiment (eval/freq_sweep.h) — demonstrations
// at every rate, one shared CAT, policies per task, rate, method and seed, closed-loop
// evaluation, Table-3-shaped report. trajcat experiment ablate: the tokenizer ablations
// (eval/ablation.h).

#include <memory>

#include <fmt/format.h>

#include "commands.h"
#include "device_flag.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/eval/ablation.h"
#include "trajcat/eval/freq_sweep.h"
#include "trajcat/eval/sweep_merge.h"

namespace trajcat::cli {
namespace {

/// The flags both experiments take: seed, the budget of every tokenizer and every policy,
/// threads, jobs and quiet.
struct SharedFlags {
  uint64_t& seed;
  std::string& cat_preset;
  int64_t& cat_steps;
  int64_t& cat_batch;
  std::string& cat_delta_units;
  std::string& policy_preset;
  int64_t& policy_steps;
  int64_t& policy_batch;
  int& threads;
  int& jobs;
  bool& quiet;
};

void add_shared_flags(CLI::App* cmd, const SharedFlags& f) {
  cmd->add_option("--seed", f.seed, "seed for demos, training and evaluation")
      ->capture_default_str();
  cmd->add_option("--cat-preset", f.cat_preset, "tokenizer preset")->capture_default_str();
  cmd->add_option("--cat-steps", f.cat_steps, "steps per tokenizer")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--cat-batch", f.cat_batch, "tokenizer batch")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--cat-delta-units", f.cat_delta_units,
                  "tokenizer's delta units: second (one scale at every rate) or step (as "
                  "recorded, the default before 2026-12-23); train-tokenizer --delta-units")
      ->capture_default_str()
      ->check(CLI::IsMember({"step", "second"}));
  cmd->add_option("--policy-preset", f.policy_preset, "policy preset: tiny | small | base")
      ->capture_default_str();
  cmd->add_option("--policy-steps", f.policy_steps, "steps per policy")
      ->capture_default_str()
      ->check(count());
  cmd->add_option("--policy-batch", f.policy_batch, "batch per policy")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--threads", f.threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  cmd->add_option("--jobs", f.jobs,
                  "policies trained and evaluated at once, one thread each (results do not "
                  "change)")
      ->capture_default_str()
      ->check(count(1, kMaxThreads));
  cmd->add_flag("--quiet", f.quiet, "no progress output");
}

/// The report's files, then one line per hypothesis test.
void print_hypotheses(const eval::FreqSweepResult& r) {
  fmt::print("{} policies → {}, {}, {}, {} (commands: {})\n", r.cells.size(), r.table_path,
             r.csv_path, r.summary_path, r.plot_path, r.log_path);
  for (const auto& t : r.statistics.tests) {
    fmt::print("{} {}: {:+.1f} points ({:+.1f} to {:+.1f}): {}\n", t.hypothesis, t.task,
               100 * t.estimate, 100 * t.ci.low, 100 * t.ci.high, t.verdict);
  }
}

void add_freq_sweep(CLI::App* experiment) {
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
  add_shared_flags(
      cmd, {o->seed, o->cat_preset, o->cat_steps, o->cat_batch, o->cat_delta_units,
            o->policy_preset, o->policy_steps, o->policy_batch, o->threads, o->jobs, o->quiet});
  cmd->add_option("--cat-lr", o->cat_lr, "tokenizer peak learning rate")->capture_default_str();
  cmd->add_option("--cat-tokenizer", o->cat_tokenizer,
                  "a trained tokenizer for every cat cell instead of training one here (e.g. one "
                  "trained on several sweeps' demos/: the protocol's one tokenizer)");
  cmd->add_option("--cat-balance", o->cat_balance,
                  "how the tokenizer trained here weights its task-and-rate files: none (every "
                  "window alike) or files (an equal share each); train-tokenizer --balance")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "files"}));
  cmd->add_option("--vq-steps", o->vq_steps, "steps of the shared VQ codec (0 = its default)")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--policy-lr", o->policy_lr, "policy peak learning rate")->capture_default_str();
  add_device_flag(*cmd, o->device);
  cmd->callback([o, tasks, rates, methods] {
    check_output_directory("--out", o->out, {});
    o->tasks = parse_string_list(*tasks);
    o->rates = parse_number_list(*rates, "--fs");
    o->methods = parse_string_list(*methods);
    eval::FreqSweepResult r = eval::run_freq_sweep(*o);
    print_hypotheses(r);
  });
}

/// The measuring flags of ablate: real data for reconstruction, tasks for the closed loop.
void add_ablate_measures(CLI::App* cmd, eval::AblationOptions& o, std::string& recon_rates,
                         std::string& tasks, std::string& rates) {
  cmd->add_option("--recon-data", o.recon_data, "real datasets for reconstruction (e.g. G1)");
  cmd->add_option("--recon-train-episodes", o.recon_train_episodes, "their training episodes")
      ->capture_default_str()
      ->check(episode_list());
  cmd->add_option("--recon-test-episodes", o.recon_test_episodes, "their held-out episodes")
      ->capture_default_str()
      ->check(episode_list());
  cmd->add_option("--recon-fs", recon_rates, "rates the held-out episodes are measured at")
      ->capture_default_str()
      ->check(rate_list());
  cmd->add_option("--recon-input-fs", o.recon_input_fs, "rate of files that record none");
  cmd->add_option("--tasks", tasks, "simulated tasks for the closed loop (\"\" = none)")
      ->capture_default_str();
  cmd->add_option("--fs", rates, "control rates of the closed loop")
      ->capture_default_str()
      ->check(rate_list());
  cmd->add_option("--demos", o.demos, "demonstrations per task and rate")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--episodes", o.episodes, "evaluation episodes per policy")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--train-seeds", o.train_seeds, "policies per task, rate and variant")
      ->capture_default_str()
      ->check(count(1, 1000));
}

void add_ablate(CLI::App* experiment) {
  auto o = std::make_shared<eval::AblationOptions>();
  auto studies = std::make_shared<std::string>("pos,k,lambda,mask");
  auto recon_rates = std::make_shared<std::string>("10,30,60,75");
  auto tasks = std::make_shared<std::string>("lift,stack");
  auto rates = std::make_shared<std::string>("10,50");
  CLI::App* cmd = experiment->add_subcommand(
      "ablate",
      "The paper's tokenizer ablations (positional encoding, K, lambda, decoder mask): held-out "
      "reconstruction and closed-loop success per variant (resumable)");
  cmd->add_option("--studies", *studies, "pos, k, lambda, mask, comma-separated")
      ->capture_default_str()
      ->check(name_list());
  cmd->add_option("--out", o->out, "output directory (rerun to resume)")->required();
  add_ablate_measures(cmd, *o, *recon_rates, *tasks, *rates);
  cmd->add_flag("--report-only", o->report_only,
                "train, collect and evaluate nothing: tabulate the finished variants, the "
                "others as 'not finished'");
  add_device_flag(*cmd, o->device);
  add_shared_flags(
      cmd, {o->seed, o->cat_preset, o->cat_steps, o->cat_batch, o->cat_delta_units,
            o->policy_preset, o->policy_steps, o->policy_batch, o->threads, o->jobs, o->quiet});
  cmd->callback([o, studies, recon_rates, tasks, rates] {
    check_output_directory("--out", o->out, o->recon_data);
    o->studies = parse_string_list(*studies);
    o->recon_rates = parse_number_list(*recon_rates, "--recon-fs");
    o->tasks = parse_string_list(*tasks);
    o->rates = parse_number_list(*rates, "--fs");
    const eval::AblationResult r = eval::run_ablation(*o);
    fmt::print("ablate: {} variants → {}, {}, {}\n", r.rows.size(), r.table_path, r.csv_path,
               r.plot_path);
  });
}

void add_sweep_merge(CLI::App* experiment) {
  auto o = std::make_shared<eval::SweepMergeOptions>();
  CLI::App* cmd = experiment->add_subcommand(
      "sweep-merge",
      "One report (table, intervals, H1/H2 over every task, plot) from freq-sweep runs made in "
      "pieces, one task per piece; nothing is trained again");
  cmd->add_option("--sweeps", o->sweeps, "freq-sweep output directories")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", o->out, "output directory of the merged report")->required();
  cmd->add_option("--bootstrap", o->bootstrap, "bootstrap resamples for the intervals")
      ->capture_default_str()
      ->check(count(100, 10000000));
  cmd->add_option("--seed", o->seed, "bootstrap seed")->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "do not echo the merge command");
  cmd->callback([o] {
    check_output_directory("--out", o->out, o->sweeps);
    const eval::FreqSweepResult r = eval::merge_sweeps(*o);
    print_hypotheses(r);
  });
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  CLI::App* experiment = app.add_subcommand("experiment", "Run an experiment end to end");
  experiment->require_subcommand(1);
  add_freq_sweep(experiment);
  add_ablate(experiment);
  add_sweep_merge(experiment);
}

}  // namespace trajcat::cli
