#include "trajcat/data/resample.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

/// A position on the source grid: step `index` plus a fraction in [0, 1) of the next step.
struct GridPos {
  int64_t index;
  double frac;
};

/// Source position of output row k, snapped onto integer steps within round-off.
GridPos source_pos(int64_t k, double fs, double target_fs) {
  double u = static_cast<double>(k) * fs / target_fs;
  double nearest = std::round(u);
  if (std::abs(u - nearest) <= 1e-9 * std::max(1.0, u)) u = nearest;
  double whole = std::floor(u);
  return {static_cast<int64_t>(whole), u - whole};
}

/// Source positions of the M output rows k / target_fs on irregular source times (seconds after
/// step 0, strictly increasing): the step at or before each time plus the fraction of that step,
/// snapped onto a source time within 1e-9 s (relative to the time, at least 1 s).
std::vector<GridPos> timestamp_grid(const std::vector<double>& times, int64_t M, double target_fs) {
  const auto T = static_cast<int64_t>(times.size());
  std::vector<GridPos> grid(static_cast<size_t>(M));
  int64_t i = 0;
  for (int64_t k = 0; k < M; ++k) {
    const double s = static_cast<double>(k) / target_fs;
    const double tolerance = 1e-9 * std::max(1.0, s);
    while (i + 1 < T && times[static_cast<size_t>(i + 1)] <= s + tolerance) ++i;
    const double lo = times[static_cast<size_t>(i)];
    double frac = 0.0;
    if (i + 1 < T && std::abs(s - lo) > tolerance) {
      frac = (s - lo) / (times[static_cast<size_t>(i + 1)] - lo);
    }
    grid[static_cast<size_t>(k)] = {i, std::clamp(frac, 0.0, 1.0 - 1e-12)};
  }
  return grid;
}

/// Linear interpolation of column c of a [T, k] array at `pos` (clamped to the last row).
/// The source frame nearest each grid position (images are picked, never blended).
std::vector<int64_t> nearest_frames(const std::vector<GridPos>& grid, int64_t frames) {
  std::vector<int64_t> index(grid.size());
  for (size_t k = 0; k < grid.size(); ++k) {
    const int64_t i = grid[k].index + (grid[k].frac >= 0.5 ? 1 : 0);
    index[k] = std::min(i, frames - 1);
  }
  return index;
}

double lerp_at(const Array2f& a, int64_t c, GridPos pos) {
  if (pos.index >= a.rows - 1) return a.at(a.rows - 1, c);
  double lo = a.at(pos.index, c);
  if (pos.frac == 0.0) return lo;
  return lo + pos.frac * (static_cast<double>(a.at(pos.index + 1, c)) - lo);
}

Array2f resample_linear(const Array2f& src, const std::vector<GridPos>& grid) {
  Array2f out(static_cast<int64_t>(grid.size()), src.cols);
  for (int64_t k = 0; k < out.rows; ++k) {
    for (int64_t c = 0; c < src.cols; ++c) {
      out.at(k, c) = static_cast<float>(lerp_at(src, c, grid[static_cast<size_t>(k)]));
    }
  }
  return out;
}

void resample_gripper(const Array2f& src, int64_t d, const std::vector<GridPos>& grid,
                      Array2f& out) {
  for (int64_t k = 0; k < out.rows; ++k) {
    int64_t i = std::min(grid[static_cast<size_t>(k)].index, src.rows - 1);
    out.at(k, d) = src.at(i, d);
  }
}

void resample_delta(const Array2f& src, int64_t d, const std::vector<GridPos>& grid, Array2f& out) {
  const int64_t T = src.rows;
  std::vector<double> cumulative(static_cast<size_t>(T + 1), 0.0);  // P at knots 0..T
  for (int64_t t = 0; t < T; ++t) {
    cumulative[static_cast<size_t>(t + 1)] = cumulative[static_cast<size_t>(t)] + src.at(t, d);
  }
  auto position = [&](GridPos pos) {
    if (pos.index >= T) return cumulative[static_cast<size_t>(T)];
    return cumulative[static_cast<size_t>(pos.index)] + pos.frac * src.at(pos.index, d);
  };
  double previous = position(grid[0]);
  for (int64_t k = 0; k < out.rows; ++k) {
    double next = k + 1 < out.rows ? position(grid[static_cast<size_t>(k + 1)])
                                   : cumulative[static_cast<size_t>(T)];
    out.at(k, d) = static_cast<float>(next - previous);
    previous = next;
  }
}

}  // namespace

int64_t resampled_length(const Episode& episode, double target_fs) {
  if (!episode.has_timestamps()) {
    return resampled_length(episode.num_frames(), episode.fs, target_fs);
  }
  TRAJCAT_CHECK(std::isfinite(target_fs) && target_fs > 0,
                "resample: target rate must be a positive finite number of Hz, got {}", target_fs);
  double span_steps = episode.time_of(episode.num_frames() - 1) * target_fs;
  return static_cast<int64_t>(std::floor(span_steps + 1e-9 * std::max(1.0, span_steps))) + 1;
}

int64_t resampled_length(int64_t num_frames, double fs, double target_fs) {
  TRAJCAT_CHECK(num_frames >= 1, "resample: need at least one frame, got {}", num_frames);
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0 && std::isfinite(target_fs) && target_fs > 0,
                "resample: rates must be positive finite Hz, got {} -> {}", fs, target_fs);
  double span_steps = static_cast<double>(num_frames - 1) * target_fs / fs;
  return static_cast<int64_t>(std::floor(span_steps + 1e-9 * std::max(1.0, span_steps))) + 1;
}

Episode resample(const Episode& episode, double target_fs) {
  TRAJCAT_CHECK(std::isfinite(target_fs) && target_fs > 0,
                "resample: target rate must be a positive finite number of Hz, got {}", target_fs);
  TRAJCAT_CHECK(std::isfinite(episode.fs) && episode.fs > 0,
                "resample: {}: source rate must be a positive finite number of Hz, got {}",
                episode.where(), episode.fs);
  episode.validate(/*require_rate=*/true, /*check_finite=*/false);
  if (target_fs == episode.fs && !episode.has_timestamps()) return episode;

  const int64_t M = resampled_length(episode, target_fs);
  std::vector<GridPos> grid(static_cast<size_t>(M));
  if (episode.has_timestamps()) {
    std::vector<double> times(episode.timestamps.size());
    for (size_t t = 0; t < times.size(); ++t) times[t] = episode.time_of(static_cast<int64_t>(t));
    grid = timestamp_grid(times, M, target_fs);
  } else {
    for (int64_t k = 0; k < M; ++k)
      grid[static_cast<size_t>(k)] = source_pos(k, episode.fs, target_fs);
  }

  Episode out = episode;
  out.fs = target_fs;
  out.timestamps.clear();
  out.actions = resample_linear(episode.actions, grid);
  for (int64_t d = 0; d < episode.action_dim(); ++d) {
    switch (episode.kind(d)) {
      case ActionKind::kAbsolute:
        break;
      case ActionKind::kGripper:
        resample_gripper(episode.actions, d, grid, out.actions);
        break;
      case ActionKind::kDelta:
        resample_delta(episode.actions, d, grid, out.actions);
        break;
    }
  }
  for (auto& [name, stream] : out.observations) {
    stream = resample_linear(episode.observations.at(name), grid);
  }
  for (auto& [name, stream] : out.images)
    stream = pick_frames(stream, nearest_frames(grid, stream.frames));
  return out;
}

Dataset resample(const Dataset& dataset, double target_fs) {
  Dataset out;
  out.format = dataset.format;
  out.source = dataset.source;
  out.episodes.reserve(dataset.episodes.size());
  for (const auto& e : dataset.episodes) out.episodes.push_back(resample(e, target_fs));
  return out;
}

}  // namespace trajcat::data
