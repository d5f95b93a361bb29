// trajcat eval: closed-loop evaluation of a trained policy in a simulated task
// (eval/closed_loop.h): success rate with a Wilson 95% interval, time to success, failures.

#include <memory>

#include <ATen/Parallel.h>
#include <fmt/format.h>

#include "commands.h"
#include "flag_checks.h"
#include "sim_commands.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/eval/closed_loop.h"
#include "trajcat/policy/policy.h"

namespace trajcat::cli {
namespace {

struct EvalArgs {
  std::string policy;
  eval::ClosedLoopOptions options;
  std::string json;
  int threads = 1;
  bool overwrite = false;
  SimFlags sim;
};

void run(EvalArgs& a) {
  check_output({"--json", a.json, FileKind::kJson}, {a.policy}, a.overwrite);
  check_output_directory("--render", a.options.render_dir, {a.policy});
  at::set_num_threads(resolve_threads(a.threads));
  policy::Policy policy = policy::Policy::load(a.policy, a.options.seed);
  a.options.controller = a.sim.controller();
  eval::ClosedLoopReport r = eval::evaluate_policy(policy, a.options);
  std::string failures;
  for (const auto& [type, count] : r.failures) failures += fmt::format(" {} {}", type, count);
  fmt::print(
      "{} @ {:g} Hz: {}/{} successes = {:.1f}% (Wilson 95% {:.1f}–{:.1f}%), mean time to "
      "success {:.2f} s, failures:{} ({:.1f} s wall)\n",
      r.task, r.fs, r.successes, r.episodes, 100 * r.success_rate, 100 * r.interval.low,
      100 * r.interval.high, r.mean_time_to_success_s, failures.empty() ? " none" : failures,
      r.wall_s);
  for (const auto& v : r.videos) fmt::print("  video: {}\n", v);
  if (!a.json.empty()) {
    nlohmann::json j = r.to_json();
    j["policy"] = a.policy;
    write_file_atomic(a.json, j.dump(2) + "\n");
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto& o = a->options;
  CLI::App* cmd =
      app.add_subcommand("eval", "Evaluate a policy in closed loop in a simulated task");
  cmd->add_option("--policy", a->policy, "policy checkpoint (trajcat train-policy)")->required();
  cmd->add_option("--task", o.task, "task name (trajcat sim tasks)")->required();
  cmd->add_option("--fs", o.fs, "control rate in Hz")->required()->check(rate_hz());
  cmd->add_option("--episodes", o.episodes, "episodes")->capture_default_str()->check(count());
  cmd->add_option("--seed", o.seed, "first seed; episode i uses seed + i")->capture_default_str();
  cmd->add_option("--execute", o.execute, "actions executed per prediction (default ⌊N/2⌋)")
      ->check(count());
  cmd->add_option("--time-limit", o.time_limit_s, "episode limit in s (default: the task's)")
      ->check(seconds(0.01, 3600));
  cmd->add_option("--json", a->json, "write the report (every episode) as JSON");
  cmd->add_option("--render", o.render_dir, "write MP4s of the first episodes to this directory");
  cmd->add_option("--render-episodes", o.render_episodes, "episodes to render")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--camera", o.camera, "camera for --render (default: the task's)");
  cmd->add_option("--threads", a->threads, "CPU threads for the policy (0: all cores)")
      ->capture_default_str()
      ->check(threads());
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->add_flag("--quiet", o.quiet, "no progress output");
  a->sim.add_to(*cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
