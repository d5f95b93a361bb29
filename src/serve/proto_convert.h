#pragma once
/// Between the wire messages (proto/trajcat/serve/v1/policy.proto) and trajcat's own types.
#include <nlohmann/json_fwd.hpp>

#include "trajcat/policy/policy_config.h"
#include "trajcat/serve/act_query.h"
#include "trajcat/serve/latency_recorder.h"
#include "trajcat/serve/v1/policy.pb.h"

namespace trajcat::serve {

inline constexpr const char* kProtocol = "trajcat.serve.v1";

/// The query a request asks (times from times_s, or from count). Throws trajcat::Error naming
/// the field for a duplicated stream, both or neither of times_s and count, or a bad count.
ActQuery query_from_proto(const v1::ActRequest& request, const ServeLimits& limits);
void query_to_proto(const ActQuery& query, v1::ActRequest& request);

void actions_to_proto(const TimedActions& actions, v1::ActResponse& response);
/// Throws trajcat::Error when the response's sizes disagree.
TimedActions actions_from_proto(const v1::ActResponse& response);

void info_to_proto(const policy::PolicyConfig& config, const nlohmann::json& training,
                   const LatencySummary& latency, const ServeLimits& limits, v1::PolicyInfo& info);

}  // namespace trajcat::serve
