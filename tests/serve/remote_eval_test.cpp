// Closed loop through the server: the same episodes as in process, the runtime section filled,
// and at 10 Hz real time no deadline missed.

#include "trajcat/serve/remote_eval.h"

#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "serve/serve_fixture.h"
#include "trajcat/policy/policy.h"
#include "trajcat/serve/policy_server.h"

namespace trajcat::serve {
namespace {

eval::ClosedLoopOptions lift(double fs) {
  eval::ClosedLoopOptions o;
  o.task = "lift";
  o.fs = fs;
  o.episodes = 2;
  o.seed = 100;
  o.time_limit_s = 1.5;
  o.quiet = true;
  return o;
}

TEST(RemoteEval, RunsEpisodesThroughTheServer) {
  ServerOptions so;
  so.policy = testing::tiny_policy();
  so.listen = "127.0.0.1:0";
  so.log_sessions = false;
  PolicyServer server(so);
  ::trajcat::testing::ScratchDir dir;
  RemoteEvalOptions r;
  r.client.address = "127.0.0.1:" + std::to_string(server.port());
  r.real_time = true;
  r.trace_csv = dir.file("trace.csv");
  const eval::ClosedLoopReport report = evaluate_through_server(lift(10), r);
  EXPECT_EQ(report.episodes, 2);
  ASSERT_EQ(report.outcomes.size(), 2u);
  EXPECT_EQ(report.outcomes[0].steps, 15);
  const nlohmann::json& rt = report.runtime;
  ASSERT_TRUE(rt.is_object());
  EXPECT_EQ(rt["steps"].get<int64_t>(), 30);
  EXPECT_EQ(rt["deadline_misses"].get<int64_t>(), 0);
  EXPECT_EQ(rt["failed_requests"].get<int64_t>(), 0);
  EXPECT_GE(rt["requests"].get<int64_t>(), 4);  // a first chunk and a refill per episode
  EXPECT_GT(rt["server_latency_ms"]["count"].get<int64_t>(), 0);
  EXPECT_EQ(rt["queue_depth"]["chunk_steps"].get<int64_t>(), 10);
  // Real time: 2 × 1.5 s of control, not faster.
  EXPECT_GE(report.wall_s, 2.7);
  std::ifstream trace(r.trace_csv);
  std::string header;
  std::getline(trace, header);
  EXPECT_EQ(header, "episode,step,time_s,depth,held,round_trip_ms");
  EXPECT_EQ(nlohmann::json::parse(report.to_json().dump())["runtime"]["steps"], 30);
}

TEST(RemoteEval, UnreachableServerIsAClearError) {
  RemoteEvalOptions r;
  r.client.address = "127.0.0.1:1";  // nothing listens there
  r.client.timeout_s = 0.5;
  const std::string message =
      ::trajcat::testing::error_of([&] { evaluate_through_server(lift(10), r); });
  EXPECT_NE(message.find("127.0.0.1:1 GetInfo"), std::string::npos) << message;
}

}  // namespace
}  // namespace trajcat::serve
