#include "trajcat/serve/act_query.h"

#include <cmath>
#include <set>

#include "trajcat/core/error.h"

namespace trajcat::serve {
namespace {

void check_observation(const policy::ObservationMap& obs, const policy::PolicyConfig& config) {
  std::set<std::string> known;
  for (const policy::ObsStream& s : config.obs) {
    known.insert(s.name);
    auto it = obs.find(s.name);
    TRAJCAT_CHECK(it != obs.end(), "observation.{}: missing (the policy reads {} values)", s.name,
                  s.dim);
    TRAJCAT_CHECK(static_cast<int64_t>(it->second.size()) == s.dim,
                  "observation.{}: {} values, expected {}", s.name, it->second.size(), s.dim);
    for (size_t i = 0; i < it->second.size(); ++i) {
      TRAJCAT_CHECK(std::isfinite(it->second[i]), "observation.{}[{}]: {} is not finite", s.name, i,
                    it->second[i]);
    }
  }
  for (const auto& [name, values] : obs) {
    TRAJCAT_CHECK(known.count(name) == 1, "observation.{}: unknown stream ({} values)", name,
                  values.size());
  }
}

void check_task(const std::string& task, const policy::PolicyConfig& config) {
  if (task.empty() && config.tasks.size() <= 1) return;
  for (const std::string& t : config.tasks) {
    if (t == task) return;
  }
  fail("task: '{}' is not one of the policy's {} tasks", task, config.tasks.size());
}

void check_rate(double fs, const ServeLimits& limits) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0 && fs <= limits.max_control_rate_hz,
                "control_rate_hz: {} Hz (expected > 0 and ≤ {} Hz)", fs,
                limits.max_control_rate_hz);
}

void check_times(const ActQuery& q, double window_s, const ServeLimits& limits) {
  TRAJCAT_CHECK(std::isfinite(q.observation_time_s), "observation_time_s: {} is not finite",
                q.observation_time_s);
  TRAJCAT_CHECK(!q.times_s.empty(), "times_s: no action times (give times_s or count)");
  TRAJCAT_CHECK(q.times_s.size() <= limits.max_actions, "times_s: {} times (at most {})",
                q.times_s.size(), limits.max_actions);
  const double tolerance = 1e-9 * std::max(1.0, std::abs(q.observation_time_s));
  for (size_t i = 0; i < q.times_s.size(); ++i) {
    const double t = q.times_s[i];
    TRAJCAT_CHECK(std::isfinite(t), "times_s[{}]: {} is not finite", i, t);
    const double offset = t - q.observation_time_s;
    TRAJCAT_CHECK(offset >= -tolerance && offset <= window_s + tolerance,
                  "times_s[{}]: {} s after the observation (expected 0 to the policy's {} s "
                  "window)",
                  i, offset, window_s);
    TRAJCAT_CHECK(i == 0 || t >= q.times_s[i - 1], "times_s[{}]: {} is before times_s[{}] = {}", i,
                  t, i - 1, q.times_s[i - 1]);
  }
}

}  // namespace

std::vector<double> times_for_count(uint32_t count, double observation_time_s, double start_s,
                                    double fs, const ServeLimits& limits) {
  check_rate(fs, limits);
  TRAJCAT_CHECK(count >= 1 && count <= limits.max_actions, "count: {} (expected 1 to {})", count,
                limits.max_actions);
  TRAJCAT_CHECK(std::isfinite(start_s), "start_time_s: {} is not finite", start_s);
  const double start = start_s == 0 ? observation_time_s : start_s;
  std::vector<double> times(count);
  for (uint32_t i = 0; i < count; ++i) times[i] = start + i / fs;
  return times;
}

void validate_query(const ActQuery& q, const policy::PolicyConfig& config,
                    const ServeLimits& limits) {
  check_observation(q.observation, config);
  check_task(q.task, config);
  check_rate(q.control_rate_hz, limits);
  check_times(q, config.window_s, limits);
}

}  // namespace trajcat::serve
