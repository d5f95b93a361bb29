// The gRPC policy server on loopback: metadata, actions equal to the in-process policy's,
// sessions, and every hostile input the issue lists (bad fields, NaN, random bytes to each
// method, oversized messages, wrong tokens, a client killed mid-stream, overload, a server
// restarted under a running client). The server must answer each one and stay up.

#include "trajcat/serve/policy_server.h"

#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>

#include "serve/serve_fixture.h"
#include "trajcat/codec/codec_fit.h"
#include "trajcat/policy/policy.h"
#include "trajcat/serve/action_queue.h"
#include "trajcat/serve/policy_client.h"
#include "trajcat/serve/v1/policy.grpc.pb.h"
#include "trajcat/sim/env.h"

namespace trajcat::serve {
namespace {

using testing::tiny_policy;

ServerOptions options() {
  ServerOptions o;
  o.policy = tiny_policy();
  o.listen = "127.0.0.1:0";
  o.log_sessions = false;
  return o;
}

std::string address(const PolicyServer& server) {
  return "127.0.0.1:" + std::to_string(server.port());
}

/// The streams the tiny policy reads, from a real lift observation.
policy::ObservationMap observation(const policy::PolicyConfig& config, uint64_t seed = 1) {
  sim::Env env("lift", {});
  const sim::Observation all = env.reset(seed);
  policy::ObservationMap obs;
  for (const auto& s : config.obs) obs[s.name] = all.at(s.name);
  return obs;
}

v1::ActRequest request(const policy::PolicyConfig& config, uint32_t count = 5) {
  ActQuery q;
  q.observation = observation(config);
  q.observation_time_s = 3.0;
  q.control_rate_hz = 10;
  v1::ActRequest r;
  for (const auto& [name, values] : q.observation) {
    auto* s = r.add_observation();
    s->set_name(name);
    s->mutable_values()->Add(values.begin(), values.end());
  }
  r.set_observation_time_s(q.observation_time_s);
  r.set_control_rate_hz(q.control_rate_hz);
  r.set_count(count);
  return r;
}

std::unique_ptr<v1::PolicyService::Stub> stub(const std::string& addr) {
  return v1::PolicyService::NewStub(grpc::CreateChannel(addr, grpc::InsecureChannelCredentials()));
}

grpc::Status call_act(v1::PolicyService::Stub& s, const v1::ActRequest& r,
                      v1::ActResponse* out = nullptr) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  v1::ActResponse response;
  grpc::Status status = s.Act(&context, r, &response);
  if (out) *out = response;
  return status;
}

/// A unary call with raw bytes to any method (grpc::GenericStub).
grpc::Status raw_call(const std::string& addr, const std::string& method, const std::string& bytes,
                      std::string* reply = nullptr) {
  auto channel = grpc::CreateChannel(addr, grpc::InsecureChannelCredentials());
  grpc::GenericStub generic(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request(&slice, 1);
  auto call = generic.PrepareUnaryCall(&context, method, request, &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  EXPECT_TRUE(cq.Next(&tag, &ok));
  if (reply && status.ok()) {
    std::vector<grpc::Slice> slices;
    (void)response.Dump(&slices);
    reply->clear();
    for (const auto& s : slices) reply->append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

TEST(PolicyServer, InfoDescribesThePolicy) {
  PolicyServer server(options());
  PolicyClient client({address(server), "", "", 5.0});
  const ServerInfo info = client.info();
  EXPECT_EQ(info.protocol, "trajcat.serve.v1");
  EXPECT_EQ(info.action_dim, 7);
  EXPECT_EQ(info.representation, "raw");
  EXPECT_DOUBLE_EQ(info.window_s, 1.0);
  ASSERT_EQ(info.trained_rates_hz.size(), 1u);
  EXPECT_DOUBLE_EQ(info.trained_rates_hz[0], 10.0);
  EXPECT_FALSE(info.observation_streams.empty());
  EXPECT_EQ(info.action_kinds.size(), 7u);
  EXPECT_EQ(info.latency.count, 0u);
}

/// A FAST policy on the fixture's demonstrations, 2 steps (its streams rarely decode unless
/// constrained), sampled at a high temperature.
std::string untrained_fast_policy(bool constrained) {
  const std::filesystem::path dir = std::filesystem::path(tiny_policy()).parent_path();
  const std::string demos = (dir / "lift-10hz.hdf5").string();
  const std::string codec = (dir / "fast.codec").string();
  if (!std::filesystem::exists(codec)) {
    codec::fit_codec_on_files("fast", nlohmann::json::object(), {demos}, {}, 1.0, codec);
  }
  policy::PolicyTrainOptions o;
  o.data = {demos};
  o.out = (dir / (constrained ? "fast-constrained.ckpt" : "fast.ckpt")).string();
  o.representation = "fast";
  o.codec = codec;
  o.preset = "tiny";
  o.steps = 2;
  o.batch = 8;
  o.temperature = 20;
  o.constrained_decoding = constrained;
  o.threads = 1;
  o.quiet = true;
  policy::train_policy(o);
  return o.out;
}

TEST(PolicyServer, TokenPolicyErrorsStayWithTheirQuery) {
  for (bool constrained : {false, true}) {
    ServerOptions o = options();
    o.policy = untrained_fast_policy(constrained);
    o.max_batch = 4;
    PolicyServer server(o);
    const policy::PolicyConfig config = policy::Policy::load(o.policy).config();
    std::vector<grpc::Status> statuses(8);
    std::vector<std::thread> clients;
    for (size_t i = 0; i < statuses.size(); ++i) {
      clients.emplace_back([&, i] {
        auto s = stub(address(server));
        v1::ActRequest r = request(config);
        r.set_seed(100 + i);
        statuses[i] = call_act(*s, r);
      });
    }
    for (auto& c : clients) c.join();
    int failed = 0;
    for (const auto& st : statuses) {
      if (st.ok()) continue;
      ++failed;
      EXPECT_EQ(st.error_code(), grpc::StatusCode::INTERNAL) << st.error_message();
      EXPECT_NE(st.error_message().find("fast decode"), std::string::npos) << st.error_message();
    }
    if (constrained) {
      EXPECT_EQ(failed, 0);
    } else {
      EXPECT_GT(failed, 0);  // random streams do not decode: each call gets its own error
    }
    // The server answers on.
    PolicyClient client({address(server), "", "", 5.0});
    EXPECT_EQ(client.info().representation, "fast");
  }
}

TEST(PolicyServer, ActionsEqualTheInProcessPolicy) {
  PolicyServer server(options());
  PolicyClient client({address(server), "", "", 5.0});
  policy::Policy local = policy::Policy::load(tiny_policy());
  ActQuery q;
  q.observation = observation(local.config());
  q.observation_time_s = 12.0;
  q.control_rate_hz = 10;
  q.times_s = {12.1, 12.25, 12.9};
  q.seed = 5;
  const TimedActions remote = client.act(q);
  at::Generator generator = at::detail::createCPUGenerator(5);
  const data::Array2f expected = local.act_at(q.observation, 10, {0.1, 0.25, 0.9}, "", &generator);
  ASSERT_EQ(remote.actions.rows, 3);
  ASSERT_EQ(remote.actions.cols, 7);
  for (size_t i = 0; i < expected.values.size(); ++i) {
    EXPECT_NEAR(remote.actions.values[i], expected.values[i], 1e-6) << i;
  }
  EXPECT_EQ(remote.times_s, q.times_s);
  EXPECT_EQ(client.info().latency.count, 1u);
}

TEST(PolicyServer, BatchedPredictionEqualsOneByOne) {
  policy::Policy local = policy::Policy::load(tiny_policy());
  std::vector<policy::ObservationMap> obs;
  std::vector<at::Generator> batch_noise, single_noise;
  for (uint64_t i = 0; i < 3; ++i) {
    obs.push_back(observation(local.config(), 1 + i));
    batch_noise.push_back(at::detail::createCPUGenerator(20 + i));
    single_noise.push_back(at::detail::createCPUGenerator(20 + i));
  }
  std::vector<policy::Policy::TimedQuery> queries;
  for (size_t i = 0; i < 3; ++i) {
    queries.push_back(
        {&obs[i], "", 20.0, {0.0, 0.05 * static_cast<double>(i + 1), 1.0}, &batch_noise[i]});
  }
  const std::vector<data::Array2f> batched = local.act_at_batch(queries);
  ASSERT_EQ(batched.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const data::Array2f one = local.act_at(obs[i], 20.0, queries[i].times, "", &single_noise[i]);
    ASSERT_EQ(one.values.size(), batched[i].values.size());
    for (size_t k = 0; k < one.values.size(); ++k) {
      EXPECT_NEAR(batched[i].values[k], one.values[k], 1e-4) << i << " " << k;
    }
  }
  // A raw policy batches one chunk length: a query at another rate is refused, named.
  queries[2].fs = 10.0;
  EXPECT_NE(::trajcat::testing::error_of([&] {
              local.act_at_batch(queries);
            }).find("query 2 at 10 Hz predicts 10 tokens"),
            std::string::npos);
  queries[2].fs = 20.0;
  queries[1].times = {2.0};  // past the window: the query is named
  EXPECT_NE(::trajcat::testing::error_of([&] {
              local.act_at_batch(queries);
            }).find("query 1 of the batch"),
            std::string::npos);
}

TEST(PolicyServer, BadRequestsAreRefusedNamingTheField) {
  PolicyServer server(options());
  auto s = stub(address(server));
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  ASSERT_TRUE(call_act(*s, request(config)).ok());

  auto expect_refused = [&](v1::ActRequest r, const std::string& field) {
    const grpc::Status status = call_act(*s, r);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
    EXPECT_NE(status.error_message().find(field), std::string::npos)
        << field << ": " << status.error_message();
  };
  v1::ActRequest r = request(config);
  r.mutable_observation(0)->mutable_values()->RemoveLast();
  expect_refused(r, "observation." + r.observation(0).name());
  r = request(config);
  r.mutable_observation(0)->set_values(0, std::nanf(""));
  expect_refused(r, "observation." + r.observation(0).name() + "[0]");
  r = request(config);
  auto* extra = r.add_observation();
  extra->set_name("joint_vel");
  expect_refused(r, "observation.joint_vel: unknown stream");
  r = request(config);
  *r.add_observation() = r.observation(0);
  expect_refused(r, "given twice");
  r = request(config);
  r.set_control_rate_hz(-3);
  expect_refused(r, "control_rate_hz");
  r = request(config);
  r.set_count(0);
  expect_refused(r, "count: 0");
  r = request(config);
  r.set_count(50);  // 5 s at 10 Hz, past the 1 s window
  expect_refused(r, "times_s[");
  r = request(config);
  r.add_times_s(3.5);
  expect_refused(r, "times_s and count");
  r = request(config);
  r.set_task("stack");
  expect_refused(r, "task");
  r = request(config);
  r.set_observation_time_s(std::numeric_limits<double>::infinity());
  expect_refused(r, "observation_time_s");
  EXPECT_TRUE(call_act(*s, request(config)).ok());  // still serving
}

TEST(PolicyServer, RandomBytesToEveryMethodNeverBringItDown) {
  PolicyServer server(options());
  const std::string addr = address(server);
  std::mt19937 rng(11);
  int answered = 0;
  for (const char* method :
       {"/trajcat.serve.v1.PolicyService/GetInfo", "/trajcat.serve.v1.PolicyService/Act",
        "/trajcat.serve.v1.PolicyService/StreamAct", "/trajcat.serve.v1.PolicyService/Nope",
        "/grpc.health.v1.Health/Check"}) {
    for (int trial = 0; trial < 12; ++trial) {
      std::string bytes(static_cast<size_t>(1 + rng() % 300), '\0');
      for (char& c : bytes) c = static_cast<char>(rng());
      const grpc::Status status = raw_call(addr, method, bytes);
      ++answered;  // any status: what matters is an answer and a live server
      (void)status;
    }
  }
  EXPECT_EQ(answered, 60);
  std::string health;
  ASSERT_TRUE(raw_call(addr, "/grpc.health.v1.Health/Check", "", &health).ok());
  EXPECT_EQ(health, std::string("\x08\x01", 2));  // status: SERVING
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  EXPECT_TRUE(call_act(*stub(addr), request(config)).ok());
}

TEST(PolicyServer, OversizedMessagesAreRefused) {
  ServerOptions o = options();
  o.limits.max_message_bytes = 64 << 10;
  PolicyServer server(o);
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  v1::ActRequest r = request(config);
  r.mutable_observation(0)->mutable_values()->Resize(100000, 1.0f);
  auto s = stub(address(server));
  EXPECT_EQ(call_act(*s, r).error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(call_act(*s, request(config)).ok());
}

TEST(PolicyServer, TokenIsRequiredWhenSet) {
  ServerOptions o = options();
  o.token = "s3cret";
  PolicyServer server(o);
  EXPECT_THROW(PolicyClient({address(server), "", "", 5.0}).info(), CallError);
  try {
    PolicyClient({address(server), "wrong", "", 5.0}).info();
    ADD_FAILURE() << "a wrong token was accepted";
  } catch (const CallError& e) {
    EXPECT_EQ(e.code(), static_cast<int>(grpc::StatusCode::UNAUTHENTICATED));
    EXPECT_NE(std::string(e.what()).find("UNAUTHENTICATED"), std::string::npos);
  }
  EXPECT_EQ(PolicyClient({address(server), "s3cret", "", 5.0}).info().action_dim, 7);
}

TEST(PolicyServer, StreamSessionsAreOrderedAndReproducible) {
  PolicyServer server(options());
  auto s = stub(address(server));
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  auto session = [&] {
    grpc::ClientContext context;
    auto stream = s->StreamAct(&context);
    std::vector<float> actions;
    for (int i = 0; i < 4; ++i) {
      v1::ActRequest r = request(config, 3);
      if (i == 0) r.set_seed(7);
      EXPECT_TRUE(stream->Write(r));
      v1::ActResponse response;
      EXPECT_TRUE(stream->Read(&response));
      EXPECT_EQ(response.request_index(), static_cast<uint64_t>(i));
      actions.insert(actions.end(), response.actions().begin(), response.actions().end());
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
    return actions;
  };
  const std::vector<float> a = session();
  EXPECT_EQ(a.size(), 4u * 3u * 7u);
  EXPECT_EQ(a, session());  // the same seed: the same noise, request after request
}

TEST(PolicyServer, BadRequestEndsOnlyItsSession) {
  PolicyServer server(options());
  auto s = stub(address(server));
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  grpc::ClientContext context;
  auto stream = s->StreamAct(&context);
  v1::ActRequest bad = request(config);
  bad.set_control_rate_hz(std::nan(""));
  ASSERT_TRUE(stream->Write(bad));
  v1::ActResponse response;
  EXPECT_FALSE(stream->Read(&response));
  const grpc::Status status = stream->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("control_rate_hz"), std::string::npos);
  EXPECT_TRUE(call_act(*s, request(config)).ok());
}

TEST(PolicyServer, ClientKilledMidStream) {
  PolicyServer server(options());
  auto s = stub(address(server));
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  for (int round = 0; round < 3; ++round) {
    auto context = std::make_unique<grpc::ClientContext>();
    auto stream = s->StreamAct(context.get());
    ASSERT_TRUE(stream->Write(request(config)));
    ASSERT_TRUE(stream->Write(request(config)));  // a second one in flight
    context->TryCancel();                         // the robot process dies
    stream.reset();
    context.reset();
  }
  EXPECT_TRUE(call_act(*s, request(config)).ok());
}

TEST(PolicyServer, OverloadIsRefusedNotQueuedWithoutBound) {
  ServerOptions o = options();
  o.max_pending = 1;
  PolicyServer server(o);
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  const v1::ActRequest r = request(config, 10);
  std::atomic<int> ok{0}, exhausted{0}, other{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 24; ++t) {
    threads.emplace_back([&] {
      auto s = stub(address(server));
      for (int i = 0; i < 6; ++i) {
        const grpc::Status status = call_act(*s, r);
        if (status.ok()) {
          ++ok;
        } else if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
          ++exhausted;
        } else {
          ++other;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_GT(ok.load(), 0);
  EXPECT_GT(exhausted.load(), 0);
  EXPECT_EQ(other.load(), 0);
  EXPECT_TRUE(call_act(*stub(address(server)), r).ok());
}

TEST(PolicyServer, ClientHoldsThroughARestartAndReconnects) {
  auto first = std::make_unique<PolicyServer>(options());
  const int port = first->port();
  const std::string addr = "127.0.0.1:" + std::to_string(port);
  PolicyClient client({addr, "", "", 0.5});
  const ServerInfo info = client.info();
  ActionQueueOptions qo;
  qo.fs = 20;
  qo.window_s = info.window_s;
  qo.retry_s = 0.02;
  ActionQueue queue([&](const ActQuery& q) { return client.act(q); }, qo);
  const policy::PolicyConfig config = policy::Policy::load(tiny_policy()).config();
  const policy::ObservationMap obs = observation(config);
  queue.start(obs, 0.0);
  first->shutdown(0.1);
  first.reset();
  int held = 0;
  bool error_seen = false;
  double t = 0;
  for (int k = 0; k < 30; ++k, t += 0.05) {  // 1.5 s of steps: the queue (1 s) runs dry
    const QueueStep s = queue.next(obs, t);
    held += s.held ? 1 : 0;
    error_seen = error_seen || !s.error.empty();
    EXPECT_EQ(s.action.size(), 7u);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GT(held, 0);
  EXPECT_TRUE(error_seen);
  ServerOptions again = options();
  again.listen = addr;
  PolicyServer second(again);
  bool recovered = false;
  for (int k = 0; k < 400 && !recovered; ++k, t += 0.05) {
    recovered = !queue.next(obs, t).held;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(recovered) << "the client never got actions from the restarted server";
}

TEST(PolicyServer, TlsWithTheServersCertificate) {
  ::trajcat::testing::ScratchDir dir;
  const std::string cert = dir.file("cert.pem"), key = dir.file("key.pem");
  const auto made = ::trajcat::testing::run_command(
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -addext "
      "subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " +
      key + " -out " + cert);
  if (made.exit_code != 0) GTEST_SKIP() << "openssl could not make a certificate: " << made.output;
  ServerOptions o = options();
  o.tls_cert = cert;
  o.tls_key = key;
  PolicyServer server(o);
  EXPECT_EQ(PolicyClient({address(server), "", cert, 5.0}).info().action_dim, 7);
  try {
    PolicyClient({address(server), "", "", 1.0}).info();  // plaintext to a TLS port
    ADD_FAILURE() << "a plaintext call reached the TLS server";
  } catch (const CallError& e) {
    EXPECT_NE(e.code(), 0);
  }
}

TEST(PolicyServer, OptionsAreChecked) {
  ServerOptions o = options();
  o.tls_cert = "cert.pem";
  EXPECT_NE(::trajcat::testing::error_of([&] { PolicyServer s(o); }).find("--tls-key"),
            std::string::npos);
  o = options();
  o.policy = "/nonexistent/policy.ckpt";
  EXPECT_THROW(PolicyServer s(o), Error);
  o = options();
  o.listen = "256.1.2.3:80";
  EXPECT_NE(::trajcat::testing::error_of([&] { PolicyServer s(o); }).find("cannot listen"),
            std::string::npos);
}

}  // namespace
}  // namespace trajcat::serve
