// Camera observations of the suite: the configured cameras render deterministically, an
// unknown camera is named with the ones that exist, and `collect` records the frames as
// robomimic's obs/<camera>_image streams.

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <string>

#include <fmt/format.h>

#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/collect.h"
#include "trajcat/sim/env.h"

namespace trajcat::sim {
namespace {

using trajcat::testing::error_of;
using trajcat::testing::ScratchDir;

double mean_pixel(const Image& image) {
  return std::accumulate(image.rgb.begin(), image.rgb.end(), 0.0) /
         static_cast<double>(image.rgb.size());
}

EnvConfig with_cameras(int size) {
  EnvConfig config;
  config.fs = 20.0;
  config.cameras = {"agentview", "eye_in_hand"};
  config.image_size = size;
  return config;
}

TEST(CameraTest, ConfiguredCamerasRenderDeterministically) {
  Env env("lift", with_cameras(32));
  env.reset(3);
  std::map<std::string, Image> first = env.camera_images();
  ASSERT_EQ(first.size(), 2u);
  for (const auto& [name, image] : first) {
    EXPECT_EQ(image.width, 32) << name;
    EXPECT_EQ(image.height, 32) << name;
    ASSERT_EQ(image.rgb.size(), 32u * 32u * 3u) << name;
    EXPECT_GT(mean_pixel(image), 5.0) << name << " is black";
    EXPECT_LT(mean_pixel(image), 250.0) << name << " is white";
  }
  EXPECT_NE(first["agentview"].rgb, first["eye_in_hand"].rgb);
  EXPECT_EQ(env.camera_images()["agentview"].rgb, first["agentview"].rgb);

  Env other("lift", with_cameras(32));
  other.reset(3);
  EXPECT_EQ(other.camera_images()["eye_in_hand"].rgb, first["eye_in_hand"].rgb);
  other.reset(4);  // another scene: the cube stands elsewhere
  EXPECT_NE(other.camera_images()["agentview"].rgb, first["agentview"].rgb);

  // The wrist camera moves with the hand.
  for (int i = 0; i < 5; ++i) env.step({0.2, 0, 0.2, 0, 0, 0, 0});
  EXPECT_NE(env.camera_images()["eye_in_hand"].rgb, first["eye_in_hand"].rgb);
}

TEST(CameraTest, NoCamerasRenderNothing) {
  Env env("lift");
  EXPECT_TRUE(env.camera_images().empty());
  const std::vector<std::string> names = env.camera_names();
  for (const char* name : {"agentview", "eye_in_hand", "perspective"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
}

TEST(CameraTest, BadCameraSettingsAreNamed) {
  EnvConfig config;
  config.cameras = {"agentview", "frontview"};
  std::string message = error_of([&] { Env env("stack", config); });
  EXPECT_NE(message.find("no camera 'frontview'"), std::string::npos) << message;
  EXPECT_NE(message.find("eye_in_hand"), std::string::npos) << message;  // the ones there are
  config.cameras = {"agentview"};
  config.image_size = 4;
  message = error_of([&] { Env env("stack", config); });
  EXPECT_NE(message.find("image size 4"), std::string::npos) << message;
}

TEST(CameraTest, CollectRecordsFramesAsRobomimicImages) {
  CollectOptions o;
  o.task = "lift";
  o.fs = 20.0;
  o.episodes = 1;
  o.cameras = {"agentview", "eye_in_hand"};
  o.image_size = 16;
  o.quiet = true;
  CollectResult r = collect_demonstrations(o);
  const data::Episode& e = r.dataset.episodes.at(0);
  ASSERT_EQ(e.images.size(), 2u);
  const data::ImageStream& agentview = e.images.at("agentview_image");
  EXPECT_EQ(data::shape_text(agentview), fmt::format("[{}, 16, 16, 3]", e.num_frames()));

  ScratchDir dir;
  const std::string path = dir.file("lift_cameras.hdf5");
  data::save_dataset(r.dataset, path);
  data::Dataset back = data::load_dataset(path);
  EXPECT_EQ(back.episodes.at(0).images.at("eye_in_hand_image").pixels,
            e.images.at("eye_in_hand_image").pixels);
  // Frame 0 is what the agentview camera shows of the episode's first state.
  Env env("lift", [] {
    EnvConfig c;
    c.fs = 20.0;
    c.cameras = {"agentview"};
    c.image_size = 16;
    return c;
  }());
  env.reset(std::stoull(e.metadata.at("seed")));
  const std::vector<uint8_t> frame0(agentview.frame(0), agentview.frame(1));
  EXPECT_EQ(env.camera_images()["agentview"].rgb, frame0);
}

}  // namespace
}  // namespace trajcat::sim
