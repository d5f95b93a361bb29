#pragma once
/// A client of trajcat.serve.v1.PolicyService (docs/serving.md): the server's policy metadata
/// and actions at given times. Blocking calls with a deadline; the channel reconnects by itself
/// when the server comes back. Errors are trajcat::Error naming the address and gRPC status
/// ("127.0.0.1:50051 Act: INVALID_ARGUMENT: observation.eef_pos: 2 values, expected 3").
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trajcat/core/error.h"
#include "trajcat/serve/act_query.h"
#include "trajcat/serve/latency_recorder.h"

namespace trajcat::serve {

struct ClientOptions {
  std::string address = "127.0.0.1:50051";
  std::string token;       ///< sent as "authorization: Bearer <token>" ("" = none)
  std::string tls_ca;      ///< PEM file of the server's CA: TLS ("" = plaintext)
  double timeout_s = 1.0;  ///< deadline of each call
};

/// What GetInfo reports, in trajcat's types.
struct ServerInfo {
  std::string protocol;
  std::vector<std::pair<std::string, int64_t>> observation_streams;
  int64_t action_dim = 0;
  std::vector<std::string> action_kinds;
  double window_s = 0;
  std::vector<double> trained_rates_hz;
  std::string representation;
  std::vector<std::string> tasks;
  LatencySummary latency;
  uint32_t max_actions = 0;
};

/// The gRPC status of a failed call, kept so callers can tell overload from bad input.
class CallError : public Error {
 public:
  CallError(const std::string& message, int code) : Error(message), code_(code) {}
  int code() const { return code_; }  ///< grpc::StatusCode
 private:
  int code_;
};

class PolicyClient {
 public:
  explicit PolicyClient(const ClientOptions& options);
  ~PolicyClient();
  PolicyClient(PolicyClient&&) noexcept;
  PolicyClient& operator=(PolicyClient&&) noexcept;

  /// Throws CallError when the call fails or misses its deadline.
  ServerInfo info();
  /// Actions at query.times_s. Throws CallError as info() does.
  TimedActions act(const ActQuery& query);
  /// Waits until the channel is connected (or timeout_s passes); true when it is.
  bool wait_connected(double timeout_s);
  const ClientOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajcat::serve
