#include "trajcat/serve/policy_server.h"

#include <atomic>
#include <chrono>
#include <exception>
#include <optional>

#include <ATen/CPUGeneratorImpl.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include "serve/inference_queue.h"
#include "serve/proto_convert.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/serve/v1/policy.grpc.pb.h"

namespace trajcat::serve {
namespace {

/// Equal strings, in time that does not depend on where they differ.
bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

class Service final : public v1::PolicyService::Service {
 public:
  Service(const ServerOptions& options, InferenceQueue& queue, LatencyRecorder& latency)
      : options_(options), queue_(queue), latency_(latency) {}

  grpc::Status GetInfo(grpc::ServerContext* context, const v1::GetInfoRequest*,
                       v1::PolicyInfo* info) override {
    if (grpc::Status s = authorize(*context); !s.ok()) return s;
    info_to_proto(queue_.config(), queue_.training(), latency_.summary(), options_.limits, *info);
    return grpc::Status::OK;
  }

  grpc::Status Act(grpc::ServerContext* context, const v1::ActRequest* request,
                   v1::ActResponse* response) override {
    if (grpc::Status s = authorize(*context); !s.ok()) return s;
    std::optional<at::Generator> seeded;
    if (request->has_seed()) seeded = at::detail::createCPUGenerator(request->seed());
    return predict(*request, seeded ? &*seeded : nullptr, *response);
  }

  grpc::Status StreamAct(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::ActResponse, v1::ActRequest>* stream) override {
    if (grpc::Status s = authorize(*context); !s.ok()) return s;
    const auto start = std::chrono::steady_clock::now();
    const uint64_t session = sessions_++;
    at::Generator generator = at::detail::createCPUGenerator(options_.seed + 1000003 * session);
    LatencyRecorder session_latency;
    v1::ActRequest request;
    grpc::Status status = grpc::Status::OK;
    uint64_t index = 0;
    while (status.ok() && stream->Read(&request)) {
      if (request.has_seed()) generator = at::detail::createCPUGenerator(request.seed());
      v1::ActResponse response;
      const auto t0 = std::chrono::steady_clock::now();
      status = predict(request, &generator, response);
      if (!status.ok()) break;
      session_latency.record(1000 * seconds_since(t0));
      response.set_request_index(index++);
      if (!stream->Write(response)) break;  // the client went away
    }
    if (options_.log_sessions) {
      spdlog::info("serve: session {} from {}: {} requests in {:.1f} s ({}), {}", session,
                   context->peer(), index, seconds_since(start), session_latency.summary().text(),
                   status.ok() ? (context->IsCancelled() ? "cancelled" : "closed")
                               : "ended: " + status.error_message());
    }
    return status;
  }

 private:
  grpc::Status authorize(const grpc::ServerContext& context) const {
    if (options_.token.empty()) return grpc::Status::OK;
    const auto& metadata = context.client_metadata();
    auto it = metadata.find("authorization");
    if (it == metadata.end()) {
      return {grpc::StatusCode::UNAUTHENTICATED, "missing 'authorization' metadata"};
    }
    const std::string given(it->second.data(), it->second.size());
    if (!same_secret(given, "Bearer " + options_.token)) {
      return {grpc::StatusCode::UNAUTHENTICATED, "wrong token"};
    }
    return grpc::Status::OK;
  }

  /// Validates, queues and answers one request; every failure becomes a status.
  grpc::Status predict(const v1::ActRequest& request, at::Generator* generator,
                       v1::ActResponse& response) {
    ActQuery query;
    try {
      query = query_from_proto(request, options_.limits);
      validate_query(query, queue_.config(), options_.limits);
    } catch (const std::exception& e) {
      return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
    }
    std::future<TimedActions> answer = queue_.submit(std::move(query), generator);
    if (!answer.valid()) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              fmt::format("server busy: {} predictions already waiting", options_.max_pending)};
    }
    try {
      const TimedActions actions = answer.get();
      latency_.record(actions.server_ms);
      actions_to_proto(actions, response);
    } catch (const std::exception& e) {
      return {grpc::StatusCode::INTERNAL, e.what()};
    }
    return grpc::Status::OK;
  }

  const ServerOptions& options_;
  InferenceQueue& queue_;
  LatencyRecorder& latency_;
  std::atomic<uint64_t> sessions_{0};
};

std::shared_ptr<grpc::ServerCredentials> server_credentials(const ServerOptions& o) {
  if (o.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions ssl;
  ssl.pem_key_cert_pairs.push_back({read_file(o.tls_key), read_file(o.tls_cert)});
  return grpc::SslServerCredentials(ssl);
}

}  // namespace

void ServerOptions::validate() const {
  TRAJCAT_CHECK(!policy.empty(), "serve: no --policy");
  TRAJCAT_CHECK(!listen.empty(), "serve: empty --listen address");
  TRAJCAT_CHECK(tls_cert.empty() == tls_key.empty(),
                "serve: --tls-cert and --tls-key go together (got only one)");
  TRAJCAT_CHECK(workers >= 1 && workers <= 64, "serve: --workers {} (expected 1 to 64)", workers);
  TRAJCAT_CHECK(max_pending >= 1, "serve: --max-pending {} (expected ≥ 1)", max_pending);
  TRAJCAT_CHECK(max_batch >= 1 && max_batch <= 1024, "serve: --max-batch {} (expected 1 to 1024)",
                max_batch);
  TRAJCAT_CHECK(limits.max_actions >= 1, "serve: --max-actions {} (expected ≥ 1)",
                limits.max_actions);
  TRAJCAT_CHECK(limits.max_message_bytes >= 1024 && limits.max_message_bytes <= (1u << 30),
                "serve: --max-message-bytes {} (expected 1 KiB to 1 GiB)",
                limits.max_message_bytes);
}

struct PolicyServer::Impl {
  explicit Impl(const ServerOptions& o)
      : options(o),
        queue(o.policy, o.workers, o.max_pending, o.max_batch, o.seed),
        service(options, queue, latency) {}
  ServerOptions options;
  InferenceQueue queue;
  LatencyRecorder latency;
  Service service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::once_flag stopped;
};

PolicyServer::PolicyServer(const ServerOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(options);
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options.listen, server_credentials(options), &impl_->port);
  builder.RegisterService(&impl_->service);
  builder.SetMaxReceiveMessageSize(static_cast<int>(options.limits.max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(options.limits.max_message_bytes));
  // Handler threads are bounded too: calls beyond them get RESOURCE_EXHAUSTED from gRPC.
  grpc::ResourceQuota quota("trajcat-serve");
  quota.SetMaxThreads(static_cast<int>(options.max_pending) + 16);
  builder.SetResourceQuota(quota);
  impl_->server = builder.BuildAndStart();
  TRAJCAT_CHECK(impl_->server && impl_->port > 0, "serve: cannot listen on {}", options.listen);
}

PolicyServer::~PolicyServer() {
  if (impl_) shutdown(0.5);
}

int PolicyServer::port() const { return impl_->port; }

void PolicyServer::wait() { impl_->server->Wait(); }

void PolicyServer::shutdown(double grace_s) {
  std::call_once(impl_->stopped, [&] {
    impl_->server->Shutdown(std::chrono::system_clock::now() +
                            std::chrono::milliseconds(static_cast<int64_t>(1000 * grace_s)));
    impl_->queue.stop();
  });
}

LatencySummary PolicyServer::latency() const { return impl_->latency.summary(); }

}  // namespace trajcat::serve
