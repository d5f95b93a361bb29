#include "trajcat/data/timestamps.h"

#include <algorithm>
#include <cmath>

#include "trajcat/core/error.h"

namespace trajcat::data {

void check_timestamps(const std::vector<double>& timestamps, int64_t frames,
                      const std::string& where) {
  TRAJCAT_CHECK(static_cast<int64_t>(timestamps.size()) == frames,
                "{}: {} timestamps for {} frames (expected one per step)", where, timestamps.size(),
                frames);
  for (size_t t = 0; t < timestamps.size(); ++t) {
    TRAJCAT_CHECK(std::isfinite(timestamps[t]), "{}: timestamp at step {} is {}", where, t,
                  timestamps[t]);
    if (t > 0) {
      TRAJCAT_CHECK(timestamps[t] > timestamps[t - 1],
                    "{}: timestamp at step {} is {} s, not after step {} at {} s (timestamps "
                    "must strictly increase)",
                    where, t, timestamps[t], t - 1, timestamps[t - 1]);
    }
  }
}

StepStats step_stats(const std::vector<double>& timestamps) {
  TRAJCAT_CHECK(timestamps.size() >= 2, "step statistics need two or more timestamps, got {}",
                timestamps.size());
  std::vector<double> steps(timestamps.size() - 1);
  for (size_t i = 0; i + 1 < timestamps.size(); ++i) {
    steps[i] = timestamps[i + 1] - timestamps[i];
  }
  StepStats s;
  s.steps = static_cast<int64_t>(steps.size());
  s.min = *std::min_element(steps.begin(), steps.end());
  s.max = *std::max_element(steps.begin(), steps.end());
  s.mean = (timestamps.back() - timestamps.front()) / static_cast<double>(steps.size());
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  s.median = steps[steps.size() / 2];
  return s;
}

bool is_regular(const std::vector<double>& timestamps, double fs) {
  if (timestamps.size() < 2) return true;
  const double step = 1.0 / fs;
  for (size_t i = 0; i + 1 < timestamps.size(); ++i) {
    if (std::abs(timestamps[i + 1] - timestamps[i] - step) > kUniformTolerance * step) {
      return false;
    }
  }
  return true;
}

namespace {

/// Printed-time rounding: 1 / 0.033333 → 30.
double snap_to_whole_hz(double fs) {
  const double whole = std::round(fs);
  return whole > 0 && std::abs(fs - whole) <= 1e-4 * fs ? whole : fs;
}

}  // namespace

double nominal_rate(const std::vector<double>& timestamps) {
  return snap_to_whole_hz(1.0 / step_stats(timestamps).mean);
}

double rate_from_timestamps(const std::vector<double>& timestamps) {
  const double median = step_stats(timestamps).median;
  if (is_regular(timestamps, 1.0 / median)) return snap_to_whole_hz(1.0 / median);
  return nominal_rate(timestamps);
}

std::vector<double> relative_times(const std::vector<double>& timestamps, double fs, int64_t start,
                                   int64_t count) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "relative times: rate must be positive Hz, got {}",
                fs);
  const auto T = static_cast<int64_t>(timestamps.size());
  TRAJCAT_CHECK(start >= 0 && (T == 0 || start < T) && count >= 0,
                "relative times: start {} / count {} outside {} timestamps", start, count, T);
  std::vector<double> out(static_cast<size_t>(count));
  for (int64_t i = 0; i < count; ++i) {
    const int64_t t = start + i;
    if (T == 0) {
      out[static_cast<size_t>(i)] = static_cast<double>(i) / fs;
    } else if (t < T) {
      out[static_cast<size_t>(i)] =
          timestamps[static_cast<size_t>(t)] - timestamps[static_cast<size_t>(start)];
    } else {
      out[static_cast<size_t>(i)] = timestamps[static_cast<size_t>(T - 1)] -
                                    timestamps[static_cast<size_t>(start)] +
                                    static_cast<double>(t - (T - 1)) / fs;
    }
  }
  return out;
}

}  // namespace trajcat::data
