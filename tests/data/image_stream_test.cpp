// Camera image streams through the data layer: the HDF5 round trip (robomimic's
// obs/<camera>_image uint8 [T, H, W, C], chunked and compressed), the keys robomimic's own
// dataset code reads by default, slicing, resampling and validation.

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "data/hdf5_handles.h"
#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/episode.h"
#include "trajcat/data/resample.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace trajcat::data {
namespace {

using trajcat::testing::error_of;
using trajcat::testing::ScratchDir;

/// Frame t of a 6×5 RGB stream: every pixel encodes (t, row, column, channel).
ImageStream numbered_frames(int64_t frames) {
  ImageStream s(frames, 6, 5, 3);
  for (int64_t t = 0; t < frames; ++t) {
    uint8_t* f = s.frame(t);
    for (int64_t k = 0; k < s.frame_bytes(); ++k) f[k] = static_cast<uint8_t>(t * 7 + k % 251);
  }
  return s;
}

Dataset camera_dataset(const std::string& source) {
  Dataset ds;
  ds.format = "robomimic-hdf5";
  ds.source = source;
  for (int i = 0; i < 2; ++i) {
    Episode e;
    e.fs = 20.0;
    e.actions = Array2f(8 + i, 2, 0.25f);
    e.observations["eef_pos"] = Array2f(8 + i, 3, 1.0f);
    e.images["agentview_image"] = numbered_frames(8 + i);
    e.images["eye_in_hand_image"] = numbered_frames(8 + i);
    e.images["eye_in_hand_image"].pixels[5] = 200;  // the two cameras differ
    e.task = "lift";
    e.source = source;
    e.index = i;
    ds.episodes.push_back(std::move(e));
  }
  return ds;
}

TEST(ImageStreamTest, Hdf5RoundTripIsExactAndCompressed) {
  ScratchDir dir;
  const std::string path = dir.file("cameras.hdf5");
  Dataset original = camera_dataset("/somewhere/on/the/writer/cameras.hdf5");
  write_robomimic_hdf5(original, path);
  {
    hdf5::File file = hdf5::open_file(path);
    hdf5::Dataset image = hdf5::open_dataset(file.get(), "data/demo_1/obs/agentview_image");
    EXPECT_EQ(hdf5::dataset_shape(image.get()), (std::vector<int64_t>{9, 6, 5, 3}));
    EXPECT_TRUE(hdf5::is_uint8(image.get()));
    hdf5::PropertyList creation(H5Dget_create_plist(image.get()));
    EXPECT_EQ(H5Pget_layout(creation.get()), H5D_CHUNKED);
    hsize_t chunk[4] = {0, 0, 0, 0};
    ASSERT_EQ(H5Pget_chunk(creation.get(), 4, chunk), 4);
    EXPECT_EQ(chunk[0], 1u);  // one frame per chunk
    EXPECT_EQ(chunk[1], 6u);
    EXPECT_GT(H5Pget_nfilters(creation.get()), 0);  // gzip
  }
  Dataset back = load_dataset(path);
  ASSERT_EQ(back.episodes.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    for (const auto& [name, stream] : original.episodes[i].images) {
      ASSERT_TRUE(back.episodes[i].images.count(name)) << name;
      const ImageStream& got = back.episodes[i].images.at(name);
      EXPECT_EQ(shape_text(got), shape_text(stream)) << name;
      EXPECT_EQ(got.pixels, stream.pixels) << name;
    }
    EXPECT_EQ(back.episodes[i].observations.count("agentview_image"), 0u);
  }
}

TEST(ImageStreamTest, ImagesAreSkippedWhenNotAsked) {
  ScratchDir dir;
  const std::string path = dir.file("cameras.hdf5");
  write_robomimic_hdf5(camera_dataset("cameras.hdf5"), path);
  LoadOptions options;
  options.load_images = false;
  Dataset back = load_dataset(path, options);
  EXPECT_TRUE(back.episodes[0].images.empty());
  EXPECT_EQ(back.episodes[0].observations.count("eef_pos"), 1u);
  EXPECT_NE(back.episodes[0].metadata.at("skipped_obs").find("obs/agentview_image"),
            std::string::npos);
}

// robomimic's SequenceDataset reads actions, rewards and dones by default and its env code
// dispatches on an integer env type; the source attribute must not record the writer's
// directories.
TEST(ImageStreamTest, FilesCarryRobomimicsDefaultKeys) {
  ScratchDir dir;
  const std::string path = dir.file("cameras.hdf5");
  write_robomimic_hdf5(camera_dataset("/home/someone/data/cameras.hdf5"), path);
  {
    hdf5::File file = hdf5::open_file(path);
    hdf5::Group demo = hdf5::open_group(file.get(), "data/demo_0");
    hdf5::Dataset rewards = hdf5::open_dataset(demo.get(), "rewards");
    hdf5::Dataset dones = hdf5::open_dataset(demo.get(), "dones");
    EXPECT_EQ(hdf5::dataset_shape(rewards.get()), (std::vector<int64_t>{8}));
    std::vector<float> d = hdf5::read_floats(dones.get());
    ASSERT_EQ(d.size(), 8u);
    EXPECT_EQ(d.back(), 1.0f);
    EXPECT_EQ(d.front(), 0.0f);
    EXPECT_EQ(hdf5::read_string_attribute(demo.get(), "source").value(), "cameras.hdf5");
    hdf5::Group data = hdf5::open_group(file.get(), "data");
    const std::string env_args = hdf5::read_string_attribute(data.get(), "env_args").value();
    EXPECT_NE(env_args.find(R"("type":2)"), std::string::npos) << env_args;
  }
  // trajcat's reader leaves out what the writer filled in, and keeps no stale source.
  Dataset back = load_dataset(path);
  EXPECT_EQ(back.episodes[0].observations.count("rewards"), 0u);
  EXPECT_EQ(back.episodes[0].observations.count("dones"), 0u);
  EXPECT_EQ(back.episodes[0].metadata.count("original_source"), 0u);
}

TEST(ImageStreamTest, RecordedRewardsAreKeptAsTheyAre) {
  ScratchDir dir;
  const std::string path = dir.file("rewards.hdf5");
  Dataset ds = camera_dataset("rewards.hdf5");
  ds.episodes[0].observations["rewards"] = Array2f(8, 1, 0.5f);
  write_robomimic_hdf5(ds, path);
  Dataset back = load_dataset(path);
  ASSERT_EQ(back.episodes[0].observations.count("rewards"), 1u);
  EXPECT_EQ(back.episodes[0].observations.at("rewards").values, std::vector<float>(8, 0.5f));
  EXPECT_EQ(back.episodes[0].observations.count("dones"), 0u);
  EXPECT_EQ(back.episodes[1].observations.count("rewards"), 0u);
}

TEST(ImageStreamTest, SliceAndResamplePickWholeFrames) {
  Episode e = camera_dataset("x.hdf5").episodes[0];  // 8 frames at 20 Hz
  Episode cut = slice_frames(e, 2, 5);
  const ImageStream& c = cut.images.at("agentview_image");
  ASSERT_EQ(c.frames, 3);
  for (int64_t t = 0; t < 3; ++t) {
    EXPECT_EQ(0, std::memcmp(c.frame(t), e.images.at("agentview_image").frame(t + 2),
                             static_cast<size_t>(c.frame_bytes())));
  }
  // 20 → 30 Hz: output k sits at source position 2k/3; the nearest source frame is taken.
  Episode up = resample(e, 30.0);
  const ImageStream& u = up.images.at("agentview_image");
  ASSERT_EQ(u.frames, up.num_frames());
  const ImageStream& src = e.images.at("agentview_image");
  const int64_t want[] = {0, 1, 1, 2, 3, 3, 4, 5};
  for (int64_t k = 0; k < 8 && k < u.frames; ++k) {
    EXPECT_EQ(0, std::memcmp(u.frame(k), src.frame(want[k]), static_cast<size_t>(u.frame_bytes())))
        << "output frame " << k;
  }
}

TEST(ImageStreamTest, InconsistentStreamsAreNamed) {
  Episode e = camera_dataset("x.hdf5").episodes[0];
  e.images["agentview_image"].frames = 7;
  e.images["agentview_image"].pixels.resize(7 * 90);
  std::string message = error_of([&] { e.validate(); });
  EXPECT_NE(message.find("agentview_image"), std::string::npos) << message;
  EXPECT_NE(message.find("7 frames"), std::string::npos) << message;

  Episode bad = camera_dataset("x.hdf5").episodes[0];
  bad.images["eye_in_hand_image"].pixels.pop_back();
  message = error_of([&] { bad.validate(); });
  EXPECT_NE(message.find("eye_in_hand_image"), std::string::npos) << message;
  EXPECT_NE(message.find("bytes"), std::string::npos) << message;

  Episode clash = camera_dataset("x.hdf5").episodes[0];
  clash.observations["agentview_image"] = Array2f(8, 1);
  ScratchDir dir;
  message = error_of([&] { write_robomimic_hdf5({{clash}, "", ""}, dir.file("clash.hdf5")); });
  EXPECT_NE(message.find("both an observation and an image stream"), std::string::npos) << message;
}

// A hand-made file whose image has another frame count than the actions.
TEST(ImageStreamTest, ImageWithWrongFrameCountIsAnError) {
  ScratchDir dir;
  const std::string path = dir.file("short.hdf5");
  Dataset ds = camera_dataset("short.hdf5");
  ds.episodes.resize(1);
  write_robomimic_hdf5(ds, path);
  {
    auto lock = hdf5::library_lock();
    hdf5::File file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
    ASSERT_TRUE(file.valid());
    ASSERT_GE(H5Ldelete(file.get(), "data/demo_0/obs/agentview_image", H5P_DEFAULT), 0);
    hdf5::Group obs = hdf5::open_group(file.get(), "data/demo_0/obs");
    ImageStream shorter = numbered_frames(5);
    hdf5::write_compressed_bytes(obs.get(), "agentview_image", {5, 6, 5, 3}, shorter.pixels.data());
  }
  const std::string message = error_of([&] { load_dataset(path); });
  EXPECT_NE(message.find("obs/agentview_image"), std::string::npos) << message;
  EXPECT_NE(message.find("5 frames"), std::string::npos) << message;
}

}  // namespace
}  // namespace trajcat::data
