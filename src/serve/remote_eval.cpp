#include "trajcat/serve/remote_eval.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/eval/line_plot.h"

namespace trajcat::serve {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kStartAttempts = 5;

struct StepRecord {
  int episode = 0;
  int64_t step = 0;
  int64_t depth = 0;
  bool held = false;
  double latency_ms = -1;
};

/// The server's actions through an ActionQueue, at wall-clock pace.
class RemoteActor : public eval::EpisodeActor {
 public:
  RemoteActor(PolicyClient& client, const ServerInfo& info, const eval::ClosedLoopOptions& o,
              const RemoteEvalOptions& r)
      : client_(client), o_(o), r_(r), queue_(request_function(), queue_options(info, o, r)) {
    for (const auto& [name, size] : info.observation_streams) streams_.push_back(name);
  }

  /// The episode's first chunk; a server that does not answer (restarting, say) is given a
  /// few tries before the evaluation stops with its error.
  void start(uint64_t seed, const sim::Observation& obs) override {
    ++episode_;
    for (int attempt = 1;; ++attempt) {
      try {
        queue_.start(read(obs), 0.0, seed);
        break;
      } catch (const CallError& e) {
        ++failed_requests_;
        last_error_ = e.what();
        if (attempt == kStartAttempts) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      }
    }
    ++predictions_;
    origin_ = Clock::now();
  }

  std::vector<float> act(const sim::Observation& obs, int64_t step) override {
    const double t = static_cast<double>(step) / o_.fs;
    if (r_.real_time) {
      const auto tick =
          origin_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
      if (Clock::now() - tick > std::chrono::duration<double>(1.0 / o_.fs)) ++late_steps_;
      std::this_thread::sleep_until(tick);
    }
    const QueueStep q = queue_.next(read(obs), t);
    if (q.requested) ++predictions_;
    if (!q.error.empty()) {
      ++failed_requests_;
      last_error_ = q.error;
    }
    if (q.latency_ms >= 0 && q.error.empty()) round_trips_ms_.push_back(q.latency_ms);
    records_.push_back({episode_, step, q.depth, q.held, q.latency_ms});
    TRAJCAT_CHECK(!q.action.empty(), "eval --server: no action from {}", client_.options().address);
    return q.action;
  }

  int64_t predictions() const override { return predictions_; }

  nlohmann::json runtime(const ServerInfo& end_info) {
    int64_t held = 0, depth_min = INT64_MAX, depth_max = 0;
    double depth_sum = 0;
    for (const StepRecord& s : records_) {
      held += s.held ? 1 : 0;
      depth_min = std::min(depth_min, s.depth);
      depth_max = std::max(depth_max, s.depth);
      depth_sum += static_cast<double>(s.depth);
    }
    const double steps = static_cast<double>(std::max<size_t>(1, records_.size()));
    std::vector<double> rt = round_trips_ms_;
    return {{"server", client_.options().address},
            {"real_time", r_.real_time},
            {"blend", to_string(r_.blend)},
            {"refill_fraction", r_.refill_fraction},
            {"steps", records_.size()},
            {"deadline_misses", held},
            {"late_steps", late_steps_},
            {"requests", predictions_},
            {"failed_requests", failed_requests_},
            {"last_error", last_error_},
            {"round_trip_ms",
             {{"count", rt.size()},
              {"p50", percentile(rt, 0.5)},
              {"p90", percentile(rt, 0.9)},
              {"p99", percentile(rt, 0.99)},
              {"max", rt.empty() ? 0.0 : rt.back()}}},
            {"server_latency_ms",
             {{"count", end_info.latency.count},
              {"p50", end_info.latency.p50_ms},
              {"p90", end_info.latency.p90_ms},
              {"p99", end_info.latency.p99_ms},
              {"max", end_info.latency.max_ms}}},
            {"queue_depth",
             {{"min", records_.empty() ? 0 : depth_min},
              {"mean", depth_sum / steps},
              {"max", depth_max},
              {"chunk_steps", queue_.chunk_steps()}}}};
  }

  void write_trace(const std::string& path) const {
    std::string csv = "episode,step,time_s,depth,held,round_trip_ms\n";
    for (const StepRecord& s : records_) {
      csv += fmt::format("{},{},{:.6f},{},{},{}\n", s.episode, s.step,
                         static_cast<double>(s.step) / o_.fs, s.depth, s.held ? 1 : 0,
                         s.latency_ms >= 0 ? fmt::format("{:.3f}", s.latency_ms) : "");
    }
    write_file_atomic(path, csv);
  }

  void write_depth_plot(const std::string& path, int episodes) const {
    eval::Panel panel{
        fmt::format("{} @ {:g} Hz through {}", o_.task, o_.fs, client_.options().address),
        "time in episode (s)",
        "actions queued",
        false,
        false,
        {}};
    for (int e = 1; e <= episodes; ++e) {
      eval::Series s{fmt::format("episode {}", e), {}, {}};
      for (const StepRecord& r : records_) {
        if (r.episode != e) continue;
        s.x.push_back(static_cast<double>(r.step) / o_.fs);
        s.y.push_back(static_cast<double>(r.depth));
      }
      if (!s.x.empty()) panel.series.push_back(std::move(s));
    }
    eval::write_line_plot_png(path, {panel}, "Action queue depth");
  }

 private:
  /// The streams the server's policy reads (it refuses others); a missing one is sent as
  /// missing, so the server's error names it.
  policy::ObservationMap read(const sim::Observation& obs) const {
    policy::ObservationMap out;
    for (const std::string& name : streams_) {
      auto it = obs.find(name);
      if (it != obs.end()) out.emplace(name, it->second);
    }
    return out;
  }

  ChunkRequest request_function() {
    return [this](const ActQuery& q) { return client_.act(q); };
  }
  static ActionQueueOptions queue_options(const ServerInfo& info, const eval::ClosedLoopOptions& o,
                                          const RemoteEvalOptions& r) {
    ActionQueueOptions q;
    q.fs = o.fs;
    q.window_s = info.window_s;
    q.task = info.tasks.size() == 1 ? "" : o.task;
    q.refill_fraction = r.refill_fraction;
    q.blend = r.blend;
    q.latency_margin_s = r.latency_margin_s;
    return q;
  }

  PolicyClient& client_;
  const eval::ClosedLoopOptions& o_;
  const RemoteEvalOptions& r_;
  ActionQueue queue_;
  Clock::time_point origin_;
  int episode_ = 0;
  int64_t predictions_ = 0, late_steps_ = 0, failed_requests_ = 0;
  std::string last_error_;
  std::vector<double> round_trips_ms_;
  std::vector<StepRecord> records_;
  std::vector<std::string> streams_;
};

}  // namespace

eval::ClosedLoopReport evaluate_through_server(const eval::ClosedLoopOptions& o,
                                               const RemoteEvalOptions& r) {
  o.validate();
  PolicyClient client(r.client);
  const ServerInfo info = client.info();
  TRAJCAT_CHECK(info.window_s > 0, "eval --server: {} reports a window of {} s", r.client.address,
                info.window_s);
  RemoteActor actor(client, info, o, r);
  eval::ClosedLoopReport report = eval::evaluate_actor(actor, o);
  report.runtime = actor.runtime(client.info());
  if (!r.trace_csv.empty()) actor.write_trace(r.trace_csv);
  if (!r.depth_plot.empty()) actor.write_depth_plot(r.depth_plot, std::min(o.episodes, 3));
  return report;
}

}  // namespace trajcat::serve
