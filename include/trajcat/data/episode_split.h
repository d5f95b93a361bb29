#pragma once
/// Dividing the episodes of a dataset into a training and a held-out part by their source
/// index (data::EpisodeSelection), as `bench-codecs --train-episodes/--test-episodes` does.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "trajcat/data/episode.h"
#include "trajcat/data/episode_selection.h"

namespace trajcat::data {

struct EpisodeSplit {
  Dataset train;
  Dataset test;
  int64_t overlap = 0;  ///< episodes in both parts (the two selections intersect)
};

/// The episodes of `all` whose source index `keep` accepts; format and source kept.
Dataset select_episodes(const Dataset& all, const std::function<bool(int64_t)>& keep);

/// Splits `all` (read from `where`) into a training and a test part. Each selection is
/// optional: a missing one is the complement of the other. Throws trajcat::Error naming `where`
/// when both are missing, a selection names an episode index the source does not have, or a
/// part comes out empty.
EpisodeSplit split_episodes(const Dataset& all, const std::optional<EpisodeSelection>& train,
                            const std::optional<EpisodeSelection>& test, const std::string& where);

/// Appends the episodes of `from` to `to` (`to` takes `from` whole when empty; sources are
/// joined with ","). Throws trajcat::Error naming the first episode whose action dimension
/// differs.
void append_episodes(Dataset& to, Dataset from);

}  // namespace trajcat::data
