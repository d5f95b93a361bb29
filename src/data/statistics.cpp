#include "trajcat/data/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "trajcat/core/error.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {

namespace {

/// Fills the timestamp fields of `s` from the timestamped episodes.
void timestamp_stats(const Dataset& dataset, DatasetStats& s) {
  std::vector<double> medians;
  for (const Episode& e : dataset.episodes) {
    if (e.timestamps.size() < 2) continue;
    StepStats steps = step_stats(e.timestamps);
    s.min_step_s = medians.empty() ? steps.min : std::min(s.min_step_s, steps.min);
    s.max_step_s = medians.empty() ? steps.max : std::max(s.max_step_s, steps.max);
    medians.push_back(steps.median);
    ++s.timestamped_episodes;
  }
  if (medians.empty()) return;
  std::nth_element(medians.begin(), medians.begin() + medians.size() / 2, medians.end());
  s.median_step_s = medians[medians.size() / 2];
}

/// Frame shapes of the first episode's image streams and their mean pixel values overall.
void image_stats(const Dataset& dataset, DatasetStats& s) {
  for (const auto& [name, stream] : dataset.episodes.front().images) {
    s.images.push_back({name, {stream.height, stream.width, stream.channels}});
    double sum = 0.0;
    double count = 0.0;
    for (const Episode& e : dataset.episodes) {
      auto it = e.images.find(name);
      if (it == e.images.end()) continue;
      for (uint8_t p : it->second.pixels) sum += p;
      count += static_cast<double>(it->second.pixels.size());
    }
    s.image_mean.push_back(count > 0 ? sum / count : 0.0);
  }
}

}  // namespace

DatasetStats compute_stats(const Dataset& dataset) {
  DatasetStats s;
  s.format = dataset.format;
  s.episodes = static_cast<int64_t>(dataset.episodes.size());
  s.action_dim = dataset.action_dim();  // throws on empty / inconsistent
  s.rates = dataset.rates();
  timestamp_stats(dataset, s);
  const Episode& first = dataset.episodes.front();
  s.action_names = first.action_names;
  for (int64_t d = 0; d < s.action_dim; ++d) s.action_kinds.push_back(to_string(first.kind(d)));
  for (const auto& [name, stream] : first.observations)
    s.observations.emplace_back(name, stream.cols);
  image_stats(dataset, s);

  const auto D = static_cast<size_t>(s.action_dim);
  std::vector<double> sum(D, 0.0), lo(D, std::numeric_limits<double>::infinity()),
      hi(D, -std::numeric_limits<double>::infinity());
  std::vector<int64_t> count(D, 0), bad(D, 0);
  s.min_episode_frames = std::numeric_limits<int64_t>::max();
  for (const Episode& e : dataset.episodes) {
    s.frames += e.num_frames();
    s.min_episode_frames = std::min(s.min_episode_frames, e.num_frames());
    s.max_episode_frames = std::max(s.max_episode_frames, e.num_frames());
    s.total_duration_s += e.duration_s();
    for (int64_t t = 0; t < e.num_frames(); ++t) {
      const float* row = e.actions.row(t);
      for (size_t d = 0; d < D; ++d) {
        double v = row[d];
        if (!std::isfinite(v)) {
          if (s.nonfinite == 0) {
            s.first_nonfinite = fmt::format("{} step {} dimension {}", e.where(), t, d);
          }
          ++s.nonfinite;
          ++bad[d];
          continue;
        }
        sum[d] += v;
        lo[d] = std::min(lo[d], v);
        hi[d] = std::max(hi[d], v);
        ++count[d];
      }
    }
  }
  std::vector<double> mean(D);
  for (size_t d = 0; d < D; ++d) mean[d] = count[d] ? sum[d] / static_cast<double>(count[d]) : 0.0;
  std::vector<double> var(D, 0.0);
  for (const Episode& e : dataset.episodes) {
    for (int64_t t = 0; t < e.num_frames(); ++t) {
      const float* row = e.actions.row(t);
      for (size_t d = 0; d < D; ++d) {
        double v = row[d];
        if (std::isfinite(v)) var[d] += (v - mean[d]) * (v - mean[d]);
      }
    }
  }
  s.action.resize(D);
  for (size_t d = 0; d < D; ++d) {
    DimensionStats& ds = s.action[d];
    ds.nonfinite = bad[d];
    if (count[d] == 0) continue;
    ds.min = lo[d];
    ds.max = hi[d];
    ds.mean = mean[d];
    ds.std = std::sqrt(var[d] / static_cast<double>(count[d]));
  }
  return s;
}

}  // namespace trajcat::data
