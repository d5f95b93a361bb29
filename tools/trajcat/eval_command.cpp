// trajcat eval: closed-loop evaluation of a trained policy in a simulated task
// (eval/closed_loop.h): success rate with a Wilson 95% interval, time to success, failures.

#include <memory>

#include <ATen/Parallel.h>
#include <fmt/format.h>

#include "commands.h"
#include "device_flag.h"
#include "flag_checks.h"
#include "sim_commands.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/eval/closed_loop.h"
#include "trajcat/policy/policy.h"
#ifdef TRAJCAT_WITH_SERVE
#include "trajcat/serve/remote_eval.h"
#include "trajcat/serve/token_file.h"
#endif

namespace trajcat::cli {
namespace {

struct EvalArgs {
  std::string policy;
  std::string server;  ///< --server: through a policy server instead of --policy
#ifdef TRAJCAT_WITH_SERVE
  serve::RemoteEvalOptions remote;
  std::string token_file, blend = "receding";
#endif
  eval::ClosedLoopOptions options;
  std::string json;
  int threads = 1;
  std::string device = "cpu";
  bool overwrite = false;
  bool constrained_decoding = false;
  SimFlags sim;
};

eval::ClosedLoopReport evaluate(EvalArgs& a) {
  TRAJCAT_CHECK(a.policy.empty() != a.server.empty(),
                "eval: give --policy (in process) or --server (through a policy server)");
  if (!a.policy.empty()) {
    at::set_num_threads(resolve_threads(a.threads));
    policy::Policy policy = policy::Policy::load(a.policy, a.options.seed, a.device);
    if (a.constrained_decoding) policy.set_constrained_decoding(true);
    return eval::evaluate_policy(policy, a.options);
  }
#ifdef TRAJCAT_WITH_SERVE
  TRAJCAT_CHECK(a.options.execute == 0,
                "--execute applies to --policy; through --server the queue's --refill decides "
                "when the next chunk is asked for");
  a.remote.client.address = a.server;
  if (!a.token_file.empty()) a.remote.client.token = serve::read_token_file(a.token_file);
  a.remote.blend = serve::parse_blend(a.blend);
  return serve::evaluate_through_server(a.options, a.remote);
#else
  fail("eval --server: this trajcat was built without gRPC (install libgrpc++-dev)");
#endif
}

void print_runtime(const nlohmann::json& rt) {
  if (rt.is_null()) return;
  fmt::print(
      "  through {}: {} steps, {} deadlines missed, {} late steps, {} requests ({} failed), "
      "round trip p50 {:.2f} ms p99 {:.2f} ms, server p50 {:.2f} ms p99 {:.2f} ms, queue "
      "depth {}–{} (mean {:.1f} of {})\n",
      rt["server"].get<std::string>(), rt["steps"].get<int64_t>(),
      rt["deadline_misses"].get<int64_t>(), rt["late_steps"].get<int64_t>(),
      rt["requests"].get<int64_t>(), rt["failed_requests"].get<int64_t>(),
      rt["round_trip_ms"]["p50"].get<double>(), rt["round_trip_ms"]["p99"].get<double>(),
      rt["server_latency_ms"]["p50"].get<double>(), rt["server_latency_ms"]["p99"].get<double>(),
      rt["queue_depth"]["min"].get<int64_t>(), rt["queue_depth"]["max"].get<int64_t>(),
      rt["queue_depth"]["mean"].get<double>(), rt["queue_depth"]["chunk_steps"].get<int64_t>());
}

void run(EvalArgs& a) {
  const std::vector<std::string> inputs =
      a.policy.empty() ? std::vector<std::string>{} : std::vector<std::string>{a.policy};
  check_output({"--json", a.json, FileKind::kJson}, inputs, a.overwrite);
  check_output_directory("--render", a.options.render_dir, inputs);
#ifdef TRAJCAT_WITH_SERVE
  check_output({"--trace", a.remote.trace_csv, FileKind::kCsv}, inputs, a.overwrite);
  check_output({"--queue-plot", a.remote.depth_plot, FileKind::kPng}, inputs, a.overwrite);
#endif
  a.options.controller = a.sim.controller();
  const eval::ClosedLoopReport r = evaluate(a);
  std::string failures;
  for (const auto& [type, count] : r.failures) failures += fmt::format(" {} {}", type, count);
  fmt::print(
      "{} @ {:g} Hz: {}/{} successes = {:.1f}% (Wilson 95% {:.1f}–{:.1f}%), mean time to "
      "success {:.2f} s, failures:{} ({:.1f} s wall)\n",
      r.task, r.fs, r.successes, r.episodes, 100 * r.success_rate, 100 * r.interval.low,
      100 * r.interval.high, r.mean_time_to_success_s, failures.empty() ? " none" : failures,
      r.wall_s);
  print_runtime(r.runtime);
  int64_t undecodable = 0, predictions = 0;
  for (const auto& e : r.outcomes) {
    undecodable += e.undecodable;
    predictions += e.predictions;
  }
  if (undecodable > 0) {
    fmt::print("  {} of {} predictions did not decode (held the last action instead)\n",
               undecodable, predictions);
  }
  for (const auto& v : r.videos) fmt::print("  video: {}\n", v);
  if (!a.json.empty()) {
    nlohmann::json j = r.to_json();
    j["policy"] = a.policy.empty() ? a.server : a.policy;
    write_file_atomic(a.json, j.dump(2) + "\n");
  }
}

/// --server's runtime flags (serve/action_queue.h, serve/remote_eval.h).
void add_remote_flags([[maybe_unused]] CLI::App& cmd, [[maybe_unused]] EvalArgs& a) {
#ifdef TRAJCAT_WITH_SERVE
  serve::RemoteEvalOptions& r = a.remote;
  cmd.add_option("--token-file", a.token_file, "--server: file whose first line is the token");
  cmd.add_option("--tls-ca", r.client.tls_ca, "--server: PEM CA of the server (TLS)");
  cmd.add_option("--timeout", r.client.timeout_s, "--server: deadline of each request (s)")
      ->capture_default_str()
      ->check(seconds(0.001, 600));
  cmd.add_option("--refill", r.refill_fraction,
                 "--server: ask for the next chunk below this fraction of a chunk queued")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  cmd.add_option("--blend", a.blend, "--server: overlap of chunks: receding, linear or none")
      ->capture_default_str();
  cmd.add_option("--latency-margin", r.latency_margin_s,
                 "--server: added to the measured latency when choosing action times (s)")
      ->capture_default_str()
      ->check(seconds(0, 10));
  cmd.add_flag("!--no-real-time", r.real_time, "--server: do not pace steps at wall-clock time");
  cmd.add_option("--trace", r.trace_csv, "--server: write every step's queue state as CSV");
  cmd.add_option("--queue-plot", r.depth_plot, "--server: PNG of the queue depth over time");
#endif
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto& o = a->options;
  CLI::App* cmd =
      app.add_subcommand("eval", "Evaluate a policy in closed loop in a simulated task");
  cmd->add_option("--policy", a->policy, "policy checkpoint (trajcat train-policy)");
  cmd->add_option("--server", a->server,
                  "evaluate through a policy server at this address (trajcat serve), paced in "
                  "real time");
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
  add_device_flag(*cmd, a->device);
  cmd->add_flag("--constrained-decoding", a->constrained_decoding,
                "fast / vq policies: generate only well-formed token streams (as if trained "
                "with --constrained-decoding)");
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->add_flag("--quiet", o.quiet, "no progress output");
  a->sim.add_to(*cmd);
  add_remote_flags(*cmd, *a);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
