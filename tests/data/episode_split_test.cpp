#include "trajcat/data/episode_split.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using testing::error_of;

/// `n` one-frame episodes with source indices 0..n-1 and action dimension `dim`.
Dataset indexed(int n, int64_t dim = 2, const std::string& source = "set.hdf5") {
  Dataset ds;
  ds.source = source;
  ds.format = "robomimic-hdf5";
  for (int i = 0; i < n; ++i) {
    Episode e;
    e.fs = 10;
    e.actions = Array2f(1, dim, static_cast<float>(i));
    e.index = i;
    e.source = source;
    ds.episodes.push_back(e);
  }
  return ds;
}

std::vector<int64_t> indices(const Dataset& ds) {
  std::vector<int64_t> out;
  for (const Episode& e : ds.episodes) out.push_back(e.index);
  return out;
}

TEST(EpisodeSplitTest, AMissingSelectionIsTheComplementOfTheOther) {
  const Dataset all = indexed(6);
  EpisodeSplit a = split_episodes(all, std::nullopt, EpisodeSelection::parse("4-5"), "set");
  EXPECT_EQ(indices(a.train), (std::vector<int64_t>{0, 1, 2, 3}));
  EXPECT_EQ(indices(a.test), (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(a.overlap, 0);
  EXPECT_EQ(a.train.source, "set.hdf5");
  EpisodeSplit b = split_episodes(all, EpisodeSelection::parse("0,2"), std::nullopt, "set");
  EXPECT_EQ(indices(b.test), (std::vector<int64_t>{1, 3, 4, 5}));
  EpisodeSplit c =
      split_episodes(all, EpisodeSelection::parse("0-3"), EpisodeSelection::parse("3-5"), "set");
  EXPECT_EQ(c.overlap, 1);
}

TEST(EpisodeSplitTest, ImpossibleSplitsNameTheSource) {
  const Dataset all = indexed(3);
  EXPECT_NE(error_of([&] {
              split_episodes(all, std::nullopt, std::nullopt, "set.hdf5");
            }).find("set.hdf5"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              split_episodes(all, std::nullopt, EpisodeSelection::parse("0-2"), "set.hdf5");
            }).find("no training episode"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              split_episodes(all, std::nullopt, EpisodeSelection::parse("7"), "set.hdf5");
            }).find("set.hdf5"),
            std::string::npos);
}

TEST(EpisodeSplitTest, AppendJoinsSourcesAndRefusesAnotherDimension) {
  Dataset to;
  append_episodes(to, indexed(2, 2, "a.hdf5"));
  append_episodes(to, indexed(1, 2, "b.hdf5"));
  EXPECT_EQ(to.episodes.size(), 3u);
  EXPECT_EQ(to.source, "a.hdf5,b.hdf5");
  EXPECT_THROW(append_episodes(to, indexed(1, 3, "c.hdf5")), Error);
  const Dataset odd = select_episodes(indexed(5), [](int64_t k) { return k % 2 == 1; });
  EXPECT_EQ(indices(odd), (std::vector<int64_t>{1, 3}));
}

}  // namespace
}  // namespace trajcat::data
