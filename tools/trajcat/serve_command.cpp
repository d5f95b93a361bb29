// trajcat serve: a policy behind gRPC (serve/policy_server.h, docs/serving.md) until SIGINT or
// SIGTERM; then the latency percentiles of every request it answered.

#include <csignal>
#include <memory>
#include <thread>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "commands.h"
#include "flag_checks.h"
#include "trajcat/core/error.h"
#include "trajcat/serve/policy_server.h"
#include "trajcat/serve/token_file.h"

namespace trajcat::cli {
namespace {

struct ServeArgs {
  serve::ServerOptions options;
  std::string token_file;
};

void run(ServeArgs& a) {
  if (!a.token_file.empty()) a.options.token = serve::read_token_file(a.token_file);
  // SIGINT / SIGTERM go to one thread that stops the server; every other thread (gRPC's
  // included, started below) inherits the blocked mask.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  serve::PolicyServer server(a.options);
  spdlog::info("serve: {} on {} (port {}), {} worker(s), queue {}{}{}", a.options.policy,
               a.options.listen, server.port(), a.options.workers, a.options.max_pending,
               a.options.token.empty() ? "" : ", token required",
               a.options.tls_cert.empty() ? "" : ", TLS");
  std::thread stopper([&] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    spdlog::info("serve: signal {}, stopping", signal);
    server.shutdown();
  });
  server.wait();
  stopper.join();
  fmt::print("serve: latency (queue wait + prediction): {}\n", server.latency().text());
}

}  // namespace

void add_serve_command(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  auto& o = a->options;
  CLI::App* cmd = app.add_subcommand(
      "serve", "Serve a policy over gRPC (trajcat.serve.v1.PolicyService) until Ctrl-C");
  cmd->add_option("--policy", o.policy, "policy checkpoint (trajcat train-policy)")->required();
  cmd->add_option("--listen", o.listen, "address:port to listen on (loopback by default)")
      ->capture_default_str();
  cmd->add_option("--token-file", a->token_file,
                  "file whose first line is a shared secret clients must send");
  cmd->add_option("--tls-cert", o.tls_cert, "PEM certificate chain (TLS; with --tls-key)");
  cmd->add_option("--tls-key", o.tls_key, "PEM private key (TLS; with --tls-cert)");
  cmd->add_option("--workers", o.workers, "prediction threads, each with its own policy copy")
      ->capture_default_str()
      ->check(count(1, 64));
  cmd->add_option("--max-pending", o.max_pending,
                  "predictions waiting at once; beyond: RESOURCE_EXHAUSTED")
      ->capture_default_str()
      ->check(count(1, 100000));
  cmd->add_option("--max-batch", o.max_batch,
                  "waiting queries answered in one batched prediction (any rate for cat policies)")
      ->capture_default_str()
      ->check(count(1, 1024));
  cmd->add_option("--max-actions", o.limits.max_actions, "actions per request at most")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--max-message-bytes", o.limits.max_message_bytes, "largest message accepted")
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "noise seed of requests that carry none")
      ->capture_default_str();
  cmd->add_flag("!--no-session-log", o.log_sessions, "no line per StreamAct session");
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
