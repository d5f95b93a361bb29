#pragma once
/// The policy server behind `trajcat serve` (docs/serving.md): gRPC service
/// trajcat.serve.v1.PolicyService (GetInfo, Act, StreamAct; proto/trajcat/serve/v1/policy.proto)
/// plus the standard grpc.health.v1 health service.
///
///   ServerOptions o;  o.policy = "lift-cat.ckpt";  o.listen = "127.0.0.1:0";
///   PolicyServer server(o);          // loads, validates, listens; throws trajcat::Error
///   int port = server.port();        // the port bound (useful with ":0")
///   server.wait();                   // until shutdown() from another thread
///
/// Every request is validated (shapes, rates, NaN/Inf, unknown streams or tasks, times outside
/// the window: INVALID_ARGUMENT naming the field); at most `max_pending` predictions wait at
/// once (RESOURCE_EXHAUSTED beyond); with a token, calls without "authorization: Bearer
/// <token>" metadata get UNAUTHENTICATED. Handlers catch everything: no input ends the process.
#include <cstdint>
#include <memory>
#include <string>

#include "trajcat/serve/act_query.h"
#include "trajcat/serve/latency_recorder.h"

namespace trajcat::serve {

struct ServerOptions {
  std::string policy;  ///< policy checkpoint (trajcat train-policy)
  std::string listen = "127.0.0.1:50051";
  std::string token;              ///< shared secret ("" = none)
  std::string tls_cert, tls_key;  ///< PEM file paths; both or neither
  int workers = 1;                ///< prediction threads, each with its own policy copy
  size_t max_pending = 32;        ///< predictions waiting at once
  size_t max_batch = 8;  ///< waiting queries answered in one prediction (Policy::act_at_batch)
  uint64_t seed = 0;     ///< noise of requests without a seed
  ServeLimits limits;
  bool log_sessions = true;  ///< one line per StreamAct session on stderr
  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
};

class PolicyServer {
 public:
  explicit PolicyServer(const ServerOptions& options);
  ~PolicyServer();
  PolicyServer(const PolicyServer&) = delete;
  PolicyServer& operator=(const PolicyServer&) = delete;

  int port() const;
  /// Blocks until shutdown().
  void wait();
  /// Stops accepting calls, finishes the ones in flight (at most `grace_s`), stops the workers.
  void shutdown(double grace_s = 2.0);
  /// Act and StreamAct latency so far (queue wait plus prediction, as the server measured).
  LatencySummary latency() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajcat::serve
