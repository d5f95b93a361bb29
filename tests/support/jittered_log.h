#pragma once
/// A synthetic irregular log for the timestamp tests: steps drawn from 0.2 to 4 ms around a
/// nominal 1 ms (a 1 kHz teleoperation log), and analytic piecewise-linear signals whose knots
/// lie on the log's own step times, so linear interpolation of the samples reproduces them.

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

namespace trajcat::testing {

/// T strictly increasing times starting at `t0`: mostly 1 ms ± 0.8 ms, every 50th step a 4 ms
/// stall and every 37th a 0.2 ms burst, so the minimum and maximum steps are 0.2 and 4 ms.
inline std::vector<double> jittered_times(int64_t T, uint64_t seed = 7, double t0 = 12.5) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(0.0002, 0.0018);
  std::vector<double> times(static_cast<size_t>(T));
  times[0] = t0;
  for (int64_t t = 1; t < T; ++t) {
    double dt = t % 50 == 0 ? 0.004 : t % 37 == 0 ? 0.0002 : step(rng);
    times[static_cast<size_t>(t)] = times[static_cast<size_t>(t - 1)] + dt;
  }
  return times;
}

/// A piecewise-linear function of time given by its knots (clamped outside).
struct PiecewiseLinear {
  std::vector<double> knot_t;
  std::vector<double> knot_v;

  double operator()(double t) const {
    if (t <= knot_t.front()) return knot_v.front();
    for (size_t i = 0; i + 1 < knot_t.size(); ++i) {
      if (t <= knot_t[i + 1]) {
        double f = (t - knot_t[i]) / (knot_t[i + 1] - knot_t[i]);
        return knot_v[i] + f * (knot_v[i + 1] - knot_v[i]);
      }
    }
    return knot_v.back();
  }
};

/// Knots at every `stride`-th of `times` (relative to times[0]) plus `end`, values from a
/// seeded walk in [-1, 1].
inline PiecewiseLinear knots_on(const std::vector<double>& times, size_t stride, double end,
                                uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  PiecewiseLinear f;
  for (size_t i = 0; i < times.size(); i += stride) {
    f.knot_t.push_back(times[i] - times[0]);
    f.knot_v.push_back(value(rng));
  }
  if (end > f.knot_t.back()) {
    f.knot_t.push_back(end);
    f.knot_v.push_back(value(rng));
  }
  return f;
}

}  // namespace trajcat::testing
