#include "trajcat/serve/policy_client.h"

#include <chrono>

#include <grpcpp/grpcpp.h>

#include "serve/proto_convert.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/serve/v1/policy.grpc.pb.h"

namespace trajcat::serve {
namespace {

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(const ClientOptions& o) {
  if (o.tls_ca.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = read_file(o.tls_ca);
  return grpc::SslCredentials(ssl);
}

const char* status_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "ERROR";
  }
}

std::chrono::system_clock::time_point deadline_after(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::microseconds(static_cast<int64_t>(1e6 * seconds));
}

}  // namespace

struct PolicyClient::Impl {
  ClientOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::PolicyService::Stub> stub;

  void prepare(grpc::ClientContext& context) const {
    context.set_deadline(deadline_after(options.timeout_s));
    if (!options.token.empty()) context.AddMetadata("authorization", "Bearer " + options.token);
  }
  [[noreturn]] void fail_call(const char* method, const grpc::Status& s) const {
    throw CallError(fmt::format("{} {}: {}: {}", options.address, method,
                                status_name(s.error_code()), s.error_message()),
                    static_cast<int>(s.error_code()));
  }
};

PolicyClient::PolicyClient(const ClientOptions& options) : impl_(std::make_unique<Impl>()) {
  TRAJCAT_CHECK(options.timeout_s > 0 && options.timeout_s < 3600,
                "client: timeout {} s (expected > 0 and < 3600)", options.timeout_s);
  impl_->options = options;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  // Reconnect quickly after a server restart (gRPC's default backoff grows to 120 s).
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 100);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 1000);
  impl_->channel = grpc::CreateCustomChannel(options.address, channel_credentials(options), args);
  impl_->stub = v1::PolicyService::NewStub(impl_->channel);
}

PolicyClient::~PolicyClient() = default;
PolicyClient::PolicyClient(PolicyClient&&) noexcept = default;
PolicyClient& PolicyClient::operator=(PolicyClient&&) noexcept = default;

const ClientOptions& PolicyClient::options() const { return impl_->options; }

bool PolicyClient::wait_connected(double timeout_s) {
  return impl_->channel->WaitForConnected(deadline_after(timeout_s));
}

ServerInfo PolicyClient::info() {
  grpc::ClientContext context;
  impl_->prepare(context);
  v1::PolicyInfo reply;
  const grpc::Status s = impl_->stub->GetInfo(&context, v1::GetInfoRequest(), &reply);
  if (!s.ok()) impl_->fail_call("GetInfo", s);
  ServerInfo info;
  info.protocol = reply.protocol();
  for (const auto& stream : reply.observation_streams()) {
    info.observation_streams.emplace_back(stream.name(), stream.size());
  }
  info.action_dim = reply.action_dim();
  info.action_kinds.assign(reply.action_kinds().begin(), reply.action_kinds().end());
  info.window_s = reply.window_s();
  info.trained_rates_hz.assign(reply.trained_rates_hz().begin(), reply.trained_rates_hz().end());
  info.representation = reply.representation();
  info.tasks.assign(reply.tasks().begin(), reply.tasks().end());
  info.latency = {reply.latency().count(), reply.latency().p50_ms(), reply.latency().p90_ms(),
                  reply.latency().p99_ms(), reply.latency().max_ms()};
  info.max_actions = reply.max_actions_per_request();
  return info;
}

TimedActions PolicyClient::act(const ActQuery& query) {
  grpc::ClientContext context;
  impl_->prepare(context);
  v1::ActRequest request;
  query_to_proto(query, request);
  v1::ActResponse reply;
  const grpc::Status s = impl_->stub->Act(&context, request, &reply);
  if (!s.ok()) impl_->fail_call("Act", s);
  return actions_from_proto(reply);
}

}  // namespace trajcat::serve
