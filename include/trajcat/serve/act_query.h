#pragma once
/// One request for actions, as the policy server sees it once decoded from the wire
/// (docs/serving.md): what the robot observed, when, at which control rate, and the times
/// (seconds, the robot's clock) it will execute the actions at. No gRPC or torch types.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "trajcat/data/array.h"
#include "trajcat/policy/observation.h"
#include "trajcat/policy/policy_config.h"

namespace trajcat::serve {

/// Limits every request is held to (refused beyond them, not truncated).
struct ServeLimits {
  uint32_t max_actions = 4096;  ///< actions per request
  double max_control_rate_hz = 2000;
  size_t max_message_bytes = 4 << 20;  ///< gRPC receive limit
};

struct ActQuery {
  policy::ObservationMap observation;  ///< stream name → values
  std::string task;                    ///< "" = the policy's only task
  double observation_time_s = 0;       ///< client clock (s)
  double control_rate_hz = 0;          ///< the robot's rate (Hz)
  std::vector<double> times_s;         ///< client clock (s), one action each
  std::optional<uint64_t> seed;        ///< noise seed (reproducible sampling)
};

/// The actions for a query: [len(times_s), action_dim] in data units.
struct TimedActions {
  std::vector<double> times_s;
  data::Array2f actions;
  double server_ms = 0;  ///< the server's queue wait plus prediction
};

/// The times a count request means: `count` actions at start + i / fs (start = the
/// observation time when start_s is 0). Throws trajcat::Error naming the field for a count
/// over the limit or an impossible rate.
std::vector<double> times_for_count(uint32_t count, double observation_time_s, double start_s,
                                    double fs, const ServeLimits& limits);

/// Checks a query against the policy it is for. Throws trajcat::Error whose message starts
/// with the offending field ("observation.eef_pos: 2 values, expected 3", "times_s[4]: ...")
/// for: an unknown or missing stream, another width, NaN/Inf, an unknown task, a rate that is
/// not finite, ≤ 0 or over the limit, no times or more than the limit, a time not finite,
/// before the observation, past its window or decreasing.
void validate_query(const ActQuery& query, const policy::PolicyConfig& config,
                    const ServeLimits& limits);

}  // namespace trajcat::serve
