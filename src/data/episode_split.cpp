#include "trajcat/data/episode_split.h"

#include <algorithm>
#include <utility>

#include "trajcat/core/error.h"

namespace trajcat::data {

Dataset select_episodes(const Dataset& all, const std::function<bool(int64_t)>& keep) {
  Dataset out;
  out.format = all.format;
  out.source = all.source;
  for (const Episode& e : all.episodes) {
    if (keep(e.index)) out.episodes.push_back(e);
  }
  return out;
}

EpisodeSplit split_episodes(const Dataset& all, const std::optional<EpisodeSelection>& train,
                            const std::optional<EpisodeSelection>& test, const std::string& where) {
  TRAJCAT_CHECK(train || test, "{}: no training or test selection to split by", where);
  int64_t available = 0;
  for (const Episode& e : all.episodes) available = std::max(available, e.index + 1);
  if (train) train->check_within(available, where);
  if (test) test->check_within(available, where);
  // Whichever selection is missing is the complement of the other.
  auto in_test = [&](int64_t k) { return test ? test->contains(k) : !train->contains(k); };
  auto in_train = [&](int64_t k) { return train ? train->contains(k) : !test->contains(k); };
  EpisodeSplit split;
  split.train = select_episodes(all, in_train);
  split.test = select_episodes(all, in_test);
  TRAJCAT_CHECK(!split.train.episodes.empty(), "{}: no training episode selected", where);
  TRAJCAT_CHECK(!split.test.episodes.empty(), "{}: no test episode selected", where);
  for (const Episode& e : split.train.episodes) split.overlap += in_test(e.index) ? 1 : 0;
  return split;
}

void append_episodes(Dataset& to, Dataset from) {
  if (to.episodes.empty()) {
    to = std::move(from);
    return;
  }
  to.source += "," + from.source;
  for (Episode& e : from.episodes) to.episodes.push_back(std::move(e));
  to.action_dim();  // throws naming the first episode whose dimension differs
}

}  // namespace trajcat::data
