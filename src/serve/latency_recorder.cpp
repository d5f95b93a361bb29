#include "trajcat/serve/latency_recorder.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace trajcat::serve {

std::string LatencySummary::text() const {
  if (count == 0) return "no requests";
  return fmt::format("n {}, p50 {:.2f} ms, p90 {:.2f} ms, p99 {:.2f} ms, max {:.2f} ms", count,
                     p50_ms, p90_ms, p99_ms, max_ms);
}

double percentile(std::vector<double>& values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const size_t index = static_cast<size_t>(std::max(1.0, rank)) - 1;
  return values[std::min(index, values.size() - 1)];
}

LatencyRecorder::LatencyRecorder(size_t capacity) : capacity_(std::max<size_t>(1, capacity)) {}

void LatencyRecorder::record(double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (ring_.size() < capacity_) {
    ring_.push_back(ms);
  } else {
    ring_[next_] = ms;
    next_ = (next_ + 1) % capacity_;
  }
  ++count_;
}

LatencySummary LatencyRecorder::summary() const {
  std::vector<double> copy;
  LatencySummary s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    copy = ring_;
    s.count = count_;
  }
  if (copy.empty()) return s;
  s.p50_ms = percentile(copy, 0.50);
  s.p90_ms = percentile(copy, 0.90);
  s.p99_ms = percentile(copy, 0.99);
  s.max_ms = copy.back();
  return s;
}

}  // namespace trajcat::serve
