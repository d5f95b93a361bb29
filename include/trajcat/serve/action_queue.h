#pragma once
/// The robot-side runtime (docs/serving.md): an action queue at the robot's control rate, fed
/// by a policy that runs elsewhere. At each control step next() hands out the action queued for
/// that step's time and, when fewer than refill_fraction × N actions remain (N = fs ·
/// window_s), asks for the next chunk on a background thread, from the current observation,
/// for the times the actions will actually run at: from the first step after the measured
/// latency (the largest of the last few round trips, plus a margin) to the end of the window.
/// A CAT policy decodes at exactly those times. When nothing is queued for a step (the answer
/// is late, or the server is down) the last action is held and the step says so.
///
/// Blending where a new chunk overlaps the queue:
///   receding: the new chunk replaces the queue from its first time on (the paper's receding
///             horizon, with refill_fraction 0.5: execute about half a window, replan);
///   linear:   a cross-fade over the overlap, from the queued actions to the new ones;
///   none:     the queued actions run out first; only the new actions after them are added.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "trajcat/serve/act_query.h"

namespace trajcat::serve {

/// A blocking request for actions (PolicyClient::act, or an in-process policy). Throws on
/// failure; the queue holds the last action and retries.
using ChunkRequest = std::function<TimedActions(const ActQuery&)>;

enum class Blend { kReceding, kLinear, kNone };
/// "receding", "linear" or "none"; throws trajcat::Error otherwise.
Blend parse_blend(const std::string& name);
const char* to_string(Blend blend);

struct ActionQueueOptions {
  double fs = 0;        ///< the robot's control rate (Hz)
  double window_s = 0;  ///< the policy's window (s): GetInfo's window_s
  std::string task;
  double refill_fraction = 0.5;  ///< ask when fewer than this × N actions remain queued
  Blend blend = Blend::kReceding;
  double latency_margin_s = 0;  ///< added to the measured latency when choosing the first time
  double retry_s = 0.05;        ///< after a failed request, wait this long before the next
  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
};

/// What one control step got.
struct QueueStep {
  std::vector<float> action;
  bool held = false;       ///< nothing queued for this step: the last action again
  bool requested = false;  ///< a request left at this step
  int64_t depth = 0;       ///< actions still queued after this one
  double latency_ms = -1;  ///< round trip of a chunk that arrived before this step (-1: none)
  std::string error;       ///< a request failure that arrived before this step ("" none)
};

class ActionQueue {
 public:
  ActionQueue(ChunkRequest request, ActionQueueOptions options);
  ~ActionQueue();
  ActionQueue(const ActionQueue&) = delete;
  ActionQueue& operator=(const ActionQueue&) = delete;

  /// Starts an episode: forgets the queue and waits for a first chunk for the whole window
  /// from `obs` at time `now` (s). With a seed, request i of the episode asks for noise seed
  /// seed + i (reproducible episodes). Throws what the request throws.
  void start(const policy::ObservationMap& obs, double now,
             std::optional<uint64_t> seed = std::nullopt);
  /// The action for the control step at time `now` (s, the clock start() used) given the
  /// current observation. Never blocks on the request.
  QueueStep next(const policy::ObservationMap& obs, double now);

  int64_t chunk_steps() const { return steps_; }
  /// The latency estimate the next request uses (s).
  double latency_estimate_s() const;

 private:
  struct Timed {
    double t;
    std::vector<float> a;
  };
  struct Finished {
    TimedActions actions;
    std::string error;
    double round_trip_s = 0;
  };
  void work();
  ActQuery query(const policy::ObservationMap& obs, double now, int64_t first_step);
  void merge(const TimedActions& chunk);
  void note_round_trip(double seconds);
  void absorb(QueueStep& step, double now);
  void maybe_request(const policy::ObservationMap& obs, double now, QueueStep& step);

  ChunkRequest request_;
  ActionQueueOptions o_;
  int64_t steps_ = 0;
  std::deque<Timed> queue_;
  std::vector<float> last_;
  std::deque<double> round_trips_;  ///< the last few, s
  double retry_after_ = -1e300;
  std::optional<uint64_t> seed_;
  uint64_t requests_ = 0;  ///< this episode's

  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<ActQuery> pending_;   ///< handed to the worker
  std::optional<Finished> finished_;  ///< answered by the worker
  bool in_flight_ = false;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace trajcat::serve
