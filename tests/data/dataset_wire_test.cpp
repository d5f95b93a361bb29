#include "trajcat/data/dataset_wire.h"

#include <gtest/gtest.h>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

Dataset sample() {
  Dataset ds;
  ds.format = "robomimic-hdf5";
  ds.source = "x.hdf5";
  for (int i = 0; i < 2; ++i) {
    Episode e;
    e.actions = Array2f(3 + i, 2);
    for (size_t k = 0; k < e.actions.values.size(); ++k) e.actions.values[k] = 0.5f * k - i;
    e.observations["eef"] = Array2f(3 + i, 1, 7.0f);
    e.fs = 20.0 + i;
    e.action_kinds = {ActionKind::kDelta, ActionKind::kGripper};
    e.action_names = {"x", "grip"};
    e.task = "lift";
    e.source = "x.hdf5";
    e.index = i;
    e.metadata["demo"] = "demo_" + std::to_string(i);
    if (i == 1) e.timestamps = {0.0, 0.049, 0.1012, 0.15};  // a jittered log keeps its times
    if (i == 1) {
      ImageStream camera(4, 2, 3, 3);
      for (size_t k = 0; k < camera.pixels.size(); ++k) camera.pixels[k] = static_cast<uint8_t>(k);
      e.images["agentview_image"] = camera;
    }
    ds.episodes.push_back(e);
  }
  return ds;
}

TEST(DatasetWireTest, RoundTripsEveryField) {
  Dataset ds = sample();
  Dataset back = decode_dataset(encode_dataset(ds), "test");
  ASSERT_EQ(back.episodes.size(), 2u);
  EXPECT_EQ(back.format, ds.format);
  EXPECT_EQ(back.source, ds.source);
  for (size_t i = 0; i < 2; ++i) {
    const Episode &a = ds.episodes[i], &b = back.episodes[i];
    EXPECT_EQ(b.actions.rows, a.actions.rows);
    EXPECT_EQ(b.actions.cols, a.actions.cols);
    EXPECT_EQ(b.actions.values, a.actions.values);
    EXPECT_EQ(b.observations.at("eef").values, a.observations.at("eef").values);
    EXPECT_EQ(b.fs, a.fs);
    EXPECT_EQ(b.action_kinds, a.action_kinds);
    EXPECT_EQ(b.action_names, a.action_names);
    EXPECT_EQ(b.task, a.task);
    EXPECT_EQ(b.index, a.index);
    EXPECT_EQ(b.metadata, a.metadata);
    EXPECT_EQ(b.timestamps, a.timestamps);
    ASSERT_EQ(b.images.size(), a.images.size());
    for (const auto& [name, stream] : a.images) {
      const ImageStream& got = b.images.at(name);
      EXPECT_EQ(shape_text(got), shape_text(stream));
      EXPECT_EQ(got.pixels, stream.pixels);
    }
  }
}

TEST(DatasetWireTest, EveryTruncationAndCorruptionIsAnError) {
  const std::string bytes = encode_dataset(sample());
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THROW(decode_dataset(std::string_view(bytes).substr(0, n), "test"), Error) << n;
  }
  EXPECT_THROW(decode_dataset(bytes + "x", "test"), Error);
  // A huge count must be refused before anything is allocated.
  for (size_t at = 8; at + 8 <= bytes.size(); at += 8) {
    std::string bad = bytes;
    for (int k = 0; k < 8; ++k) bad[at + k] = '\xff';
    try {
      Dataset ds = decode_dataset(bad, "test");
      (void)ds;
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace trajcat::data
