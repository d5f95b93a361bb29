#include "trajcat/sim/collect.h"

#include <algorithm>
#include <memory>

#include <fmt/format.h>

#include "trajcat/core/error.h"
#include "trajcat/core/progress.h"
#include "trajcat/sim/rollout.h"

namespace trajcat::sim {

CollectResult collect_demonstrations(const CollectOptions& o) {
  TRAJCAT_CHECK(o.episodes > 0, "--episodes {}: expected at least 1", o.episodes);
  EnvConfig config;
  config.fs = o.fs;
  config.controller = o.controller;
  config.time_limit_s = o.time_limit_s;
  config.cameras = o.cameras;
  config.image_size = o.image_size;
  Env env(o.task, config);
  std::unique_ptr<Expert> expert = make_expert(o.task, o.fs, config.controller, o.expert);
  const int max_attempts = o.max_attempts > 0 ? o.max_attempts : 2 * o.episodes + 10;

  CollectResult result;
  data::Dataset& dataset = result.dataset;
  dataset.format = "robomimic-hdf5";
  dataset.source = o.source;
  ProgressLine progress(fmt::format("collect {} @ {:g} Hz", o.task, o.fs), o.episodes);
  double duration = 0;
  uint64_t seed = o.seed;
  while (static_cast<int>(dataset.episodes.size()) < o.episodes) {
    TRAJCAT_CHECK(result.attempts < max_attempts,
                  "collect: only {} of {} demonstrations succeeded in {} attempts (seeds {}..{}); "
                  "raise --max-attempts or use --keep-failures",
                  dataset.episodes.size(), o.episodes, result.attempts, o.seed, seed - 1);
    ++result.attempts;
    Rollout r = record_expert_episode(env, *expert, seed++);
    if (!r.success) ++result.failed;
    if (r.success || o.keep_failures) {
      r.episode.index = static_cast<int64_t>(dataset.episodes.size());
      r.episode.source = o.source;
      duration += r.duration_s;
      dataset.episodes.push_back(std::move(r.episode));
    }
    if (!o.quiet) {
      progress.update(static_cast<int64_t>(dataset.episodes.size()),
                      {{"failed", result.failed},
                       {"mean_s", duration / std::max<size_t>(1, dataset.episodes.size())}});
    }
  }
  if (!o.quiet) progress.finish();
  result.last_seed = seed - 1;
  result.mean_duration_s = duration / static_cast<double>(dataset.episodes.size());
  return result;
}

}  // namespace trajcat::sim
