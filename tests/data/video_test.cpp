// Video frames through the FFmpeg libraries: a synthetic MP4 (made here with libavcodec's
// MPEG-4 encoder) decodes frame-exactly at its timestamps, steps off the frame grid or past the
// end are named, and corrupt or truncated files are clear errors.

#include "trajcat/data/video.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "support/test_support.h"
#include "support/video_test_writer.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using trajcat::testing::error_of;
using trajcat::testing::ScratchDir;
using trajcat::testing::synthetic_frame;
using trajcat::testing::write_test_video;

/// Mean absolute difference between a decoded frame and synthetic frame k.
double distance(const ImageStream& s, int64_t t, int k) {
  const std::vector<uint8_t> want =
      synthetic_frame(k, static_cast<int>(s.width), static_cast<int>(s.height));
  double sum = 0;
  for (int64_t i = 0; i < s.frame_bytes(); ++i) {
    sum += std::abs(static_cast<double>(s.frame(t)[i]) - want[static_cast<size_t>(i)]);
  }
  return sum / static_cast<double>(s.frame_bytes());
}

TEST(VideoTest, SyntheticVideoDecodesFrameExactlyAtItsTimestamps) {
  ScratchDir dir;
  const std::string path = dir.file("synthetic.mp4");
  write_test_video(path, 30, 10, 64, 48);
  const DecodedVideo video = decode_video(path);
  ASSERT_EQ(video.frames.frames, 30);
  EXPECT_EQ(video.frames.width, 64);
  EXPECT_EQ(video.frames.height, 48);
  EXPECT_NEAR(video.fps, 10.0, 1e-9);
  for (int k = 0; k < 30; ++k) EXPECT_NEAR(video.times[static_cast<size_t>(k)], k / 10.0, 1e-9);

  // Steps at 10 Hz from 0.5 s pick frames 5, 6, ...: each decoded frame is its own source frame
  // (lossy, so close) and far from the neighbours.
  std::vector<double> times;
  for (int t = 0; t < 20; ++t) times.push_back(0.5 + t / 10.0);
  const ImageStream steps = frames_at(video, times, 1e-4, "episode 0");
  ASSERT_EQ(steps.frames, 20);
  for (int t = 0; t < 20; ++t) {
    const double own = distance(steps, t, 5 + t);
    EXPECT_LT(own, 6.0) << "step " << t;
    EXPECT_GT(distance(steps, t, 6 + t), 3 * own + 5) << "step " << t;
  }

  VideoDecodeOptions small;
  small.width = 32;
  small.height = 24;
  small.from_s = 1.0;
  small.to_s = 2.0;
  const DecodedVideo part = decode_video(path, small);
  EXPECT_EQ(part.frames.frames, 10);
  EXPECT_EQ(part.frames.width, 32);
  EXPECT_NEAR(part.times.front(), 1.0, 1e-9);
}

// AV1, the codec of recent LeRobot datasets (decoded through libdav1d).
TEST(VideoTest, Av1DecodesToo) {
  ScratchDir dir;
  const std::string path = dir.file("av1.mp4");
  write_test_video(path, 12, 15, 64, 64, "libsvtav1");
  const DecodedVideo video = decode_video(path);
  ASSERT_EQ(video.frames.frames, 12);
  for (int k = 0; k < 12; ++k) {
    EXPECT_NEAR(video.times[static_cast<size_t>(k)], k / 15.0, 1e-9);
    EXPECT_LT(distance(video.frames, k, k), 8.0) << "frame " << k;
  }
}

TEST(VideoTest, MisalignedStepsAreNamed) {
  ScratchDir dir;
  const std::string path = dir.file("short.mp4");
  write_test_video(path, 10, 10, 32, 32);
  const DecodedVideo video = decode_video(path);
  std::string message = error_of([&] { frames_at(video, {0.0, 0.1, 0.25}, 1e-4, "episode 3"); });
  EXPECT_NE(message.find("episode 3: step 2 at 0.250000 s"), std::string::npos) << message;
  message = error_of([&] { frames_at(video, {0.9, 1.0}, 1e-4, "episode 3"); });
  EXPECT_NE(message.find("shorter than its steps"), std::string::npos) << message;
  EXPECT_NO_THROW(frames_at(video, {0.25}, 0.06, "episode 3"));  // a looser tolerance
}

TEST(VideoTest, BrokenFilesAreClearErrors) {
  ScratchDir dir;
  std::string message = error_of([&] { decode_video(dir.file("absent.mp4")); });
  EXPECT_NE(message.find("no such video file"), std::string::npos) << message;
  write_file_atomic(dir.file("text.mp4"), "this is not a video at all");
  message = error_of([&] { decode_video(dir.file("text.mp4")); });
  EXPECT_NE(message.find("text.mp4"), std::string::npos) << message;

  // Truncated and bit-flipped copies: an error naming the file, or fewer frames — never a crash.
  const std::string path = dir.file("good.mp4");
  write_test_video(path, 20, 10, 32, 32);
  const std::string bytes = read_file(path);
  for (size_t cut : {bytes.size() / 8, bytes.size() / 2, bytes.size() - 100}) {
    write_file_atomic(dir.file("cut.mp4"), bytes.substr(0, cut));
    try {
      const DecodedVideo v = decode_video(dir.file("cut.mp4"));
      EXPECT_LT(v.frames.frames, 20) << cut;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cut.mp4"), std::string::npos) << e.what();
    }
  }
  std::srand(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::string bad = bytes;
    for (int k = 0; k < 20; ++k) bad[static_cast<size_t>(std::rand()) % bad.size()] ^= 0x5a;
    write_file_atomic(dir.file("flipped.mp4"), bad);
    try {
      decode_video(dir.file("flipped.mp4"));
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("flipped.mp4"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace trajcat::data
