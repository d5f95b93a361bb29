#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "trajcat/core/error.h"
#include "trajcat/data/episode.h"

namespace trajcat::data {
namespace {

/// 10 frames, 2 action dims (absolute, delta), one observation stream, jittered timestamps.
Episode ten_frames() {
  Episode e;
  e.fs = 20.0;
  e.actions = Array2f(10, 2);
  Array2f obs(10, 3);
  for (int64_t t = 0; t < 10; ++t) {
    e.actions.at(t, 0) = static_cast<float>(t);
    e.actions.at(t, 1) = 0.5f * static_cast<float>(t);
    for (int64_t k = 0; k < 3; ++k) obs.at(t, k) = static_cast<float>(100 * t + k);
    e.timestamps.push_back(0.05 * static_cast<double>(t) + (t % 2 ? 0.001 : 0.0));
  }
  e.observations["state"] = obs;
  e.action_kinds = {ActionKind::kAbsolute, ActionKind::kDelta};
  e.action_names = {"x", "dx"};
  e.task = "door";
  e.source = "demo.hdf5";
  e.index = 3;
  e.metadata["env"] = "Door";
  return e;
}

TEST(EpisodeSliceTest, KeepsTheRowsOfEveryStreamAndTheRest) {
  const Episode e = ten_frames();
  const Episode s = slice_frames(e, 4, 7);
  s.validate();
  ASSERT_EQ(s.num_frames(), 3);
  ASSERT_EQ(s.observations.at("state").rows, 3);
  for (int64_t t = 0; t < 3; ++t) {
    EXPECT_EQ(s.actions.at(t, 0), e.actions.at(t + 4, 0));
    EXPECT_EQ(s.actions.at(t, 1), e.actions.at(t + 4, 1));
    for (int64_t k = 0; k < 3; ++k) {
      EXPECT_EQ(s.observations.at("state").at(t, k), e.observations.at("state").at(t + 4, k));
    }
    EXPECT_EQ(s.timestamps[static_cast<size_t>(t)], e.timestamps[static_cast<size_t>(t + 4)]);
  }
  EXPECT_EQ(s.fs, e.fs);
  EXPECT_EQ(s.action_kinds, e.action_kinds);
  EXPECT_EQ(s.action_names, e.action_names);
  EXPECT_EQ(s.task, "door");
  EXPECT_EQ(s.where(), e.where());
  EXPECT_EQ(s.metadata, e.metadata);
  // Times restart at the slice's first frame.
  EXPECT_DOUBLE_EQ(s.time_of(1), e.timestamps[5] - e.timestamps[4]);
}

TEST(EpisodeSliceTest, OpenEndAndTheTwoHalvesMakeTheWhole) {
  const Episode e = ten_frames();
  const Episode head = slice_frames(e, 0, 6);
  const Episode tail = slice_frames(e, 6);
  ASSERT_EQ(head.num_frames() + tail.num_frames(), e.num_frames());
  EXPECT_EQ(tail.actions.at(0, 0), 6.0f);
  EXPECT_EQ(tail.actions.at(3, 1), e.actions.at(9, 1));
}

TEST(EpisodeSliceTest, RangesOutsideTheEpisodeAreRefusedByName) {
  const Episode e = ten_frames();
  for (auto [b, en] : {std::pair<int64_t, int64_t>{-1, 3}, {5, 5}, {6, 2}, {0, 11}, {10, -1}}) {
    try {
      (void)slice_frames(e, b, en);
      ADD_FAILURE() << b << ":" << en << " accepted";
    } catch (const Error& err) {
      EXPECT_NE(std::string(err.what()).find("demo.hdf5 episode 3"), std::string::npos)
          << err.what();
      EXPECT_NE(std::string(err.what()).find("10 frames"), std::string::npos) << err.what();
    }
  }
}

}  // namespace
}  // namespace trajcat::data
