#include "serve/proto_convert.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::serve {

ActQuery query_from_proto(const v1::ActRequest& r, const ServeLimits& limits) {
  ActQuery q;
  for (const v1::ObservationStream& s : r.observation()) {
    TRAJCAT_CHECK(!s.name().empty(), "observation: a stream without a name");
    const bool fresh =
        q.observation.emplace(s.name(), std::vector<float>(s.values().begin(), s.values().end()))
            .second;
    TRAJCAT_CHECK(fresh, "observation.{}: given twice", s.name());
  }
  q.task = r.task();
  q.observation_time_s = r.observation_time_s();
  q.control_rate_hz = r.control_rate_hz();
  TRAJCAT_CHECK(!(r.times_s_size() > 0 && r.count() > 0),
                "times_s and count: give one of them, not both");
  if (r.times_s_size() > 0) {
    TRAJCAT_CHECK(static_cast<uint32_t>(r.times_s_size()) <= limits.max_actions,
                  "times_s: {} times (at most {})", r.times_s_size(), limits.max_actions);
    q.times_s.assign(r.times_s().begin(), r.times_s().end());
  } else {
    q.times_s = times_for_count(r.count(), r.observation_time_s(), r.start_time_s(),
                                r.control_rate_hz(), limits);
  }
  if (r.has_seed()) q.seed = r.seed();
  return q;
}

void query_to_proto(const ActQuery& q, v1::ActRequest& r) {
  r.Clear();
  for (const auto& [name, values] : q.observation) {
    v1::ObservationStream* s = r.add_observation();
    s->set_name(name);
    s->mutable_values()->Add(values.begin(), values.end());
  }
  r.set_task(q.task);
  r.set_observation_time_s(q.observation_time_s);
  r.set_control_rate_hz(q.control_rate_hz);
  r.mutable_times_s()->Add(q.times_s.begin(), q.times_s.end());
  if (q.seed) r.set_seed(*q.seed);
}

void actions_to_proto(const TimedActions& a, v1::ActResponse& r) {
  r.set_action_dim(static_cast<uint32_t>(a.actions.cols));
  r.mutable_times_s()->Add(a.times_s.begin(), a.times_s.end());
  r.mutable_actions()->Add(a.actions.values.begin(), a.actions.values.end());
  r.set_inference_ms(a.server_ms);
}

TimedActions actions_from_proto(const v1::ActResponse& r) {
  const int64_t rows = r.times_s_size();
  const int64_t dim = r.action_dim();
  TRAJCAT_CHECK(dim >= 1 && static_cast<int64_t>(r.actions_size()) == rows * dim,
                "server answer: {} action values for {} times × {} dims", r.actions_size(), rows,
                dim);
  TimedActions a;
  a.times_s.assign(r.times_s().begin(), r.times_s().end());
  a.actions = data::Array2f(rows, dim);
  std::copy(r.actions().begin(), r.actions().end(), a.actions.values.begin());
  a.server_ms = r.inference_ms();
  return a;
}

void info_to_proto(const policy::PolicyConfig& c, const nlohmann::json& training,
                   const LatencySummary& latency, const ServeLimits& limits, v1::PolicyInfo& info) {
  info.set_protocol(kProtocol);
  for (const policy::ObsStream& s : c.obs) {
    v1::StreamInfo* out = info.add_observation_streams();
    out->set_name(s.name);
    out->set_size(static_cast<int32_t>(s.dim));
  }
  info.set_action_dim(static_cast<int32_t>(c.action_dim));
  if (training.contains("action_kinds")) {
    for (const auto& k : training.at("action_kinds")) info.add_action_kinds(k.get<std::string>());
  }
  info.set_window_s(c.window_s);
  for (double fs : c.rates) info.add_trained_rates_hz(fs);
  info.set_representation(c.representation);
  for (const std::string& t : c.tasks) info.add_tasks(t);
  v1::LatencySummary* l = info.mutable_latency();
  l->set_count(latency.count);
  l->set_p50_ms(latency.p50_ms);
  l->set_p90_ms(latency.p90_ms);
  l->set_p99_ms(latency.p99_ms);
  l->set_max_ms(latency.max_ms);
  info.set_max_actions_per_request(limits.max_actions);
  info.set_max_control_rate_hz(limits.max_control_rate_hz);
}

}  // namespace trajcat::serve
