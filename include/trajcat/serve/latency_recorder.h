#pragma once
/// Latency samples and their percentiles, safe to record from many threads (the server's
/// request handlers) while another reads a summary. Keeps the most recent `capacity` samples.
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace trajcat::serve {

struct LatencySummary {
  uint64_t count = 0;                                     ///< every sample ever recorded
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;  ///< over the kept samples
  /// "n 120, p50 3.1 ms, p90 3.9 ms, p99 5.2 ms, max 7.0 ms" ("no requests" when empty).
  std::string text() const;
};

/// Nearest-rank percentile q ∈ [0, 1] of `values` (sorted in place); 0 when empty.
double percentile(std::vector<double>& values, double q);

class LatencyRecorder {
 public:
  explicit LatencyRecorder(size_t capacity = 100000);
  void record(double ms);
  LatencySummary summary() const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> ring_;
  size_t capacity_;
  size_t next_ = 0;
  uint64_t count_ = 0;
};

}  // namespace trajcat::serve
