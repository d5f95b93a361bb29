// trajcat_serve_load: load on a policy server over loopback. For each session count S (default
// 1, 4, 16), S clients each run a StreamAct session sending requests back to back for
// --seconds; reports requests/s over all sessions and the round-trip p50/p99 the clients saw,
// as a table and CSV (--csv). The server runs in this process (--policy) or elsewhere
// (--server ADDR).
//
//   build/bench/trajcat_serve_load --policy lift-raw.ckpt --sessions 1,4,16 --seconds 10 \
//       --fs 50 --csv serve_load.csv

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <grpcpp/grpcpp.h>
#include <CLI/CLI.hpp>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/serve/latency_recorder.h"
#include "trajcat/serve/policy_client.h"
#include "trajcat/serve/policy_server.h"
#include "trajcat/serve/v1/policy.grpc.pb.h"
#include "trajcat/sim/env.h"

namespace {

using namespace trajcat;

struct Args {
  std::string policy, server, task = "lift", csv;
  std::vector<int> sessions{1, 4, 16};
  double seconds = 10, fs = 50;
  int workers = 1;
  size_t max_batch = 8;
};

struct Result {
  int sessions = 0;
  uint64_t requests = 0, refused = 0;
  double wall_s = 0;
  serve::LatencySummary latency;
};

/// A request for a full chunk at fs from a real observation of the task.
serve::v1::ActRequest chunk_request(const serve::ServerInfo& info, const Args& a) {
  sim::Env env(a.task, {});
  const sim::Observation obs = env.reset(0);
  serve::v1::ActRequest r;
  for (const auto& [name, size] : info.observation_streams) {
    auto* s = r.add_observation();
    s->set_name(name);
    const auto& v = obs.at(name);
    s->mutable_values()->Add(v.begin(), v.end());
  }
  r.set_observation_time_s(0);
  r.set_control_rate_hz(a.fs);
  r.set_count(static_cast<uint32_t>(std::llround(a.fs * info.window_s)) - 1);
  r.set_start_time_s(1.0 / a.fs);
  return r;
}

Result run_sessions(const std::string& address, const serve::v1::ActRequest& request, int sessions,
                    double seconds) {
  serve::LatencyRecorder latency;
  std::atomic<uint64_t> requests{0}, refused{0};
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int s = 0; s < sessions; ++s) {
    threads.emplace_back([&] {
      auto stub = serve::v1::PolicyService::NewStub(
          grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
      grpc::ClientContext context;
      auto stream = stub->StreamAct(&context);
      serve::v1::ActResponse response;
      while (std::chrono::steady_clock::now() < end) {
        const auto t0 = std::chrono::steady_clock::now();
        if (!stream->Write(request) || !stream->Read(&response)) break;
        latency.record(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        ++requests;
      }
      stream->WritesDone();
      if (!stream->Finish().ok()) ++refused;
    });
  }
  for (auto& t : threads) t.join();
  Result r;
  r.sessions = sessions;
  r.requests = requests;
  r.refused = refused;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.latency = latency.summary();
  return r;
}

int run(const Args& a) {
  std::unique_ptr<serve::PolicyServer> server;
  std::string address = a.server;
  if (address.empty()) {
    serve::ServerOptions o;
    o.policy = a.policy;
    o.listen = "127.0.0.1:0";
    o.workers = a.workers;
    o.max_batch = a.max_batch;
    o.max_pending = 64;
    o.log_sessions = false;
    server = std::make_unique<serve::PolicyServer>(o);
    address = "127.0.0.1:" + std::to_string(server->port());
  }
  serve::PolicyClient client({address, "", "", 5.0});
  const serve::ServerInfo info = client.info();
  const serve::v1::ActRequest request = chunk_request(info, a);
  std::string csv =
      "sessions,requests,refused_sessions,wall_s,requests_per_s,p50_ms,p90_ms,"
      "p99_ms,max_ms\n";
  fmt::print(
      "{} policy, {} actions per request at {:g} Hz, {} worker(s), batch ≤ {}, {} s per row\n",
      info.representation, request.count(), a.fs, a.workers, a.max_batch, a.seconds);
  fmt::print(
      "| sessions | requests/s | p50 ms | p90 ms | p99 ms | max ms |\n|---|---|---|---|---|---|\n");
  for (int s : a.sessions) {
    const Result r = run_sessions(address, request, s, a.seconds);
    const double rate = static_cast<double>(r.requests) / r.wall_s;
    fmt::print("| {} | {:.1f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} |\n", s, rate, r.latency.p50_ms,
               r.latency.p90_ms, r.latency.p99_ms, r.latency.max_ms);
    std::fflush(stdout);
    csv += fmt::format("{},{},{},{:.3f},{:.2f},{:.3f},{:.3f},{:.3f},{:.3f}\n", s, r.requests,
                       r.refused, r.wall_s, rate, r.latency.p50_ms, r.latency.p90_ms,
                       r.latency.p99_ms, r.latency.max_ms);
  }
  if (!a.csv.empty()) write_file_atomic(a.csv, csv);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"Load on a trajcat policy server: sessions × requests/s and latency"};
  app.add_option("--policy", a.policy, "serve this policy checkpoint in this process");
  app.add_option("--server", a.server, "or load a running server at this address");
  app.add_option("--sessions", a.sessions, "concurrent sessions per row")->delimiter(',');
  app.add_option("--seconds", a.seconds, "seconds per row")->capture_default_str();
  app.add_option("--fs", a.fs, "control rate of the requests (Hz)")->capture_default_str();
  app.add_option("--task", a.task, "task whose observation is sent")->capture_default_str();
  app.add_option("--workers", a.workers, "in-process server: prediction threads")
      ->capture_default_str();
  app.add_option("--max-batch", a.max_batch, "in-process server: largest batched prediction")
      ->capture_default_str();
  app.add_option("--csv", a.csv, "write the rows as CSV");
  CLI11_PARSE(app, argc, argv);
  try {
    if (a.policy.empty() == a.server.empty()) fail("give --policy or --server");
    return run(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajcat_serve_load: error: %s\n", e.what());
    return 1;
  }
}
