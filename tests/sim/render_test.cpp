// Offscreen rendering (OSMesa), PNG output, contact sheets and MP4 through ffmpeg.

#include "trajcat/sim/renderer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/sim/env.h"
#include "trajcat/sim/video_writer.h"

namespace trajcat::sim {
namespace {

namespace fs = std::filesystem;

double pixel_variance(const Image& image) {
  double sum = 0, sq = 0;
  for (uint8_t v : image.rgb) {
    sum += v;
    sq += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(image.rgb.size());
  return sq / n - (sum / n) * (sum / n);
}

bool ffmpeg_available() { return std::system("ffmpeg -version > /dev/null 2>&1") == 0; }

TEST(RenderTest, RendersEveryTaskFromItsCamera) {
  for (const std::string& task : task_names()) {
    Env env(task);
    env.reset(1);
    OffscreenRenderer renderer(env.model(), 160, 120);
    Image image = renderer.render(env.data(), env.task().info().camera);
    EXPECT_EQ(image.width, 160);
    EXPECT_EQ(image.height, 120);
    ASSERT_EQ(image.rgb.size(), 160u * 120u * 3u);
    EXPECT_GT(pixel_variance(image), 100.0) << task << ": the frame looks blank";
  }
}

TEST(RenderTest, DifferentStatesGiveDifferentFrames) {
  Env env("lift");
  env.reset(0);
  OffscreenRenderer renderer(env.model(), 128, 96);
  Image before = renderer.render(env.data(), "agentview");
  for (int k = 0; k < 10; ++k) env.step({0.8f, 0.5f, -0.5f, 0, 0, 0, 1});
  Image after = renderer.render(env.data(), "agentview");
  EXPECT_NE(before.rgb, after.rgb);
}

TEST(RenderTest, BadCameraAndSizeAreErrors) {
  Env env("lift");
  EXPECT_THROW(OffscreenRenderer(env.model(), 0, 10), Error);
  EXPECT_THROW(OffscreenRenderer(env.model(), 5000, 10), Error);
  OffscreenRenderer renderer(env.model(), 32, 32);
  try {
    renderer.render(env.data(), "nowhere");
    FAIL() << "expected trajcat::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera named 'nowhere'"), std::string::npos);
  }
}

TEST(RenderTest, WritesPngAndContactSheets) {
  testing::ScratchDir dir;
  Image a{4, 2, std::vector<uint8_t>(4 * 2 * 3, 10)};
  Image b{4, 2, std::vector<uint8_t>(4 * 2 * 3, 200)};
  Image sheet = tile_images({a, b, a}, 2);
  EXPECT_EQ(sheet.width, 8);
  EXPECT_EQ(sheet.height, 4);
  EXPECT_EQ(sheet.rgb[0], 10);
  EXPECT_EQ(sheet.rgb[4 * 3], 200);          // second tile, first row
  EXPECT_EQ(sheet.rgb[(2 * 8 + 4) * 3], 0);  // empty fourth cell is black
  EXPECT_THROW(tile_images({a, Image{2, 2, std::vector<uint8_t>(12)}}, 2), Error);

  const std::string path = dir.file("sheet.png");
  write_png(sheet, path);
  std::string bytes = read_file(path);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  EXPECT_THROW(write_png(Image{2, 2, std::vector<uint8_t>(5)}, dir.file("bad.png")), Error);
  EXPECT_FALSE(fs::exists(dir.file("bad.png")));
}

TEST(RenderTest, WritesMp4ThroughFfmpeg) {
  if (!ffmpeg_available()) GTEST_SKIP() << "ffmpeg is not on PATH";
  testing::ScratchDir dir;
  const std::string path = dir.file("clip.mp4");
  {
    VideoWriter video(path, 64, 48, 10);
    for (int i = 0; i < 12; ++i) {
      video.write(Image{64, 48, std::vector<uint8_t>(64 * 48 * 3, static_cast<uint8_t>(i * 20))});
    }
    EXPECT_FALSE(fs::exists(path));  // atomic: nothing at the target before close()
    video.close();
    EXPECT_EQ(video.frames(), 12);
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_GT(fs::file_size(path), 100u);
  EXPECT_NE(read_file(path).find("ftyp"), std::string::npos);  // an MP4 container
  EXPECT_THROW(VideoWriter(dir.file("odd.mp4"), 63, 48, 10), Error);
  {
    VideoWriter abandoned(dir.file("abandoned.mp4"), 64, 48, 10);
    EXPECT_THROW(abandoned.write(Image{32, 32, std::vector<uint8_t>(32 * 32 * 3)}), Error);
  }
  EXPECT_FALSE(fs::exists(dir.file("abandoned.mp4")));
}

}  // namespace
}  // namespace trajcat::sim
