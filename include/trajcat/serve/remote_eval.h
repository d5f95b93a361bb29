#pragma once
/// Closed-loop evaluation through a policy server (`trajcat eval --server`): the same episodes,
/// success statistics and failure types as eval::evaluate_policy, but the actions come from
/// the server through the robot-side ActionQueue, paced at wall-clock real time (control step k
/// runs at k / fs seconds after the episode's first chunk arrived).
///
/// The report's `runtime` section: steps, deadlines missed (steps whose action was not ready,
/// so the last one was held), late steps (the simulator itself fell more than a step behind the
/// clock), requests and failed requests, round-trip latency p50/p90/p99/max as the client
/// measured it, the server's own latency (GetInfo at the end), queue depth min/mean/max.
#include <string>

#include "trajcat/eval/closed_loop.h"
#include "trajcat/serve/action_queue.h"
#include "trajcat/serve/policy_client.h"

namespace trajcat::serve {

struct RemoteEvalOptions {
  ClientOptions client;
  double refill_fraction = 0.5;
  Blend blend = Blend::kReceding;
  double latency_margin_s = 0;
  bool real_time = true;   ///< false: as fast as the answers come (tests)
  std::string trace_csv;   ///< every step: episode, step, time, depth, held, latency ("" none)
  std::string depth_plot;  ///< PNG of the queue depth over the first episodes ("" none)
};

/// Throws trajcat::Error when the server cannot be reached or its policy does not fit the task
/// (action or observation layout), naming the address and what differs.
eval::ClosedLoopReport evaluate_through_server(const eval::ClosedLoopOptions& options,
                                               const RemoteEvalOptions& remote);

}  // namespace trajcat::serve
