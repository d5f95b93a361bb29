#include "trajcat/data/window_resample.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

/// Source position (in steps) of time τ, snapped onto an integer within round-off (as
/// resample() does for its grid).
double source_position(double tau, double fs) {
  double u = tau * fs;
  const double nearest = std::round(u);
  if (std::abs(u - nearest) <= 1e-9 * std::max(1.0, std::abs(u))) u = nearest;
  return std::max(0.0, u);
}

/// Integrated position of one delta dimension relative to knot `first`, over the knots
/// first..last (last ≤ T): P(u) − P(first) for u in [first, T].
struct LocalIntegral {
  int64_t first = 0, last = 0;
  std::vector<double> cumulative;  ///< at knots first..last

  LocalIntegral(const Array2f& a, int64_t d, int64_t first_knot, int64_t last_knot)
      : first(first_knot), last(last_knot) {
    cumulative.assign(static_cast<size_t>(last - first + 1), 0.0);
    for (int64_t t = first; t < last; ++t) {
      cumulative[static_cast<size_t>(t - first + 1)] =
          cumulative[static_cast<size_t>(t - first)] + a.at(t, d);
    }
  }
  double at(const Array2f& a, int64_t d, double u) const {
    const int64_t i = static_cast<int64_t>(std::floor(u));
    if (i >= last) return cumulative.back();
    return cumulative[static_cast<size_t>(i - first)] + (u - static_cast<double>(i)) * a.at(i, d);
  }
};

}  // namespace

Chunk resample_window(const Episode& episode, double t0, double target_fs, int64_t steps) {
  TRAJCAT_CHECK(std::isfinite(target_fs) && target_fs > 0,
                "resample window: {}: target rate must be a positive finite number of Hz, got {}",
                episode.where(), target_fs);
  TRAJCAT_CHECK(std::isfinite(episode.fs) && episode.fs > 0,
                "resample window: {}: source rate must be a positive finite number of Hz, got {}",
                episode.where(), episode.fs);
  TRAJCAT_CHECK(steps >= 1, "resample window: {}: {} steps, need >= 1", episode.where(), steps);
  const int64_t T = episode.num_frames();
  const int64_t D = episode.action_dim();
  TRAJCAT_CHECK(T >= 1, "resample window: {}: no frames", episode.where());
  const double span = static_cast<double>(T - 1) / episode.fs;
  TRAJCAT_CHECK(std::isfinite(t0) && t0 >= 0 && t0 <= span * (1 + 1e-9) + 1e-12,
                "resample window: {}: start {} s outside [0, {}] s", episode.where(), t0, span);

  // Source positions of rows 0..steps (one past the window for the delta differences).
  std::vector<double> u(static_cast<size_t>(steps + 1));
  for (int64_t k = 0; k <= steps; ++k) {
    u[static_cast<size_t>(k)] =
        source_position(t0 + static_cast<double>(k) / target_fs, episode.fs);
  }
  const double last_step = static_cast<double>(T - 1);
  int64_t real = 0;
  while (real < steps && u[static_cast<size_t>(real)] <= last_step) ++real;
  real = std::max<int64_t>(real, 1);  // t0 ≤ span up to round-off: row 0 is real
  const bool reaches_end = real < steps || u[static_cast<size_t>(steps)] > last_step;

  Chunk c;
  c.fs = target_fs;
  c.start = std::min<int64_t>(static_cast<int64_t>(std::floor(u[0])), T - 1);
  c.actions = Array2f(steps, D);
  c.mask.assign(static_cast<size_t>(steps), 0);
  std::fill(c.mask.begin(), c.mask.begin() + real, uint8_t{1});
  const int64_t first_knot = c.start;
  const int64_t last_knot =
      std::min<int64_t>(T, static_cast<int64_t>(std::floor(u[static_cast<size_t>(steps)])) + 1);
  const Array2f& a = episode.actions;
  for (int64_t d = 0; d < D; ++d) {
    const ActionKind kind = episode.kind(d);
    if (kind == ActionKind::kDelta) {
      const LocalIntegral p(a, d, first_knot, last_knot);
      for (int64_t k = 0; k < steps; ++k) {
        double v = 0.0;
        if (k < real) {
          const double from = p.at(a, d, u[static_cast<size_t>(k)]);
          const double to = (k == real - 1 && reaches_end)
                                ? p.at(a, d, static_cast<double>(T))
                                : p.at(a, d, u[static_cast<size_t>(k + 1)]);
          v = to - from;
        }
        c.actions.at(k, d) = static_cast<float>(v);
      }
      continue;
    }
    for (int64_t k = 0; k < steps; ++k) {
      const double uk = k < real ? u[static_cast<size_t>(k)] : last_step;
      const int64_t i = std::min<int64_t>(static_cast<int64_t>(std::floor(uk)), T - 1);
      const double frac = uk - static_cast<double>(i);
      double v = a.at(i, d);
      if (kind == ActionKind::kAbsolute && i < T - 1 && frac > 0.0) {
        v += frac * (static_cast<double>(a.at(i + 1, d)) - v);
      }
      c.actions.at(k, d) = static_cast<float>(v);
    }
  }
  return c;
}

}  // namespace trajcat::data
