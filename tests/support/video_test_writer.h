#pragma once
// Test support: synthetic MP4 videos written with the FFmpeg libraries (for the video decoder
// and LeRobot video-feature tests).
#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::testing {

/// Frame k of the synthetic video: a bright bar at column 4k on a grey level 8k background, so
/// every frame is far from its neighbours. width × height × 3 RGB bytes.
std::vector<uint8_t> synthetic_frame(int k, int width, int height);

/// Writes synthetic frames first_frame .. first_frame + frames − 1 at `fps` as an MP4 with
/// `encoder` (libx264: H.264, or libsvtav1: AV1, LeRobot's two codecs) at high quality. Throws
/// trajcat::Error when FFmpeg refuses.
void write_test_video(const std::string& path, int frames, int fps, int width, int height,
                      const char* encoder = "libx264", int first_frame = 0);

}  // namespace trajcat::testing
