#pragma once
/// Video frames through the FFmpeg libraries (libavformat, libavcodec, libswscale): whatever
/// Debian's libavcodec decodes (H.264, AV1 through libdav1d, MPEG-4, ...), for LeRobot's video
/// features (`videos/.../*.mp4`). Frames come out as RGB at the file's size or a chosen one,
/// with their presentation times; frames_at() picks the frame of each recorded step by its
/// timestamp, within a tolerance, as LeRobot's own loader does.

#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/data/image_stream.h"

namespace trajcat::data {

struct DecodedVideo {
  std::string path;
  ImageStream frames;         ///< [F, H, W, 3] RGB, in presentation order
  std::vector<double> times;  ///< F presentation times (s) from the stream's start
  double fps = 0.0;           ///< the stream's average frame rate (0 when it records none)
};

struct VideoDecodeOptions {
  int64_t width = 0;  ///< scale every frame to width × height (0 × 0 = the file's size)
  int64_t height = 0;
  double from_s = 0.0;  ///< keep frames at times ≥ from_s − tolerance ...
  double to_s = -1.0;   ///< ... and < to_s − tolerance (−1 = to the end)
  double tolerance_s = 1e-4;
};

/// Decodes the first video stream of `path`. Throws trajcat::Error naming the file — and the
/// frame for a corrupt or truncated stream — when it is missing, not a video or undecodable.
DecodedVideo decode_video(const std::string& path, const VideoDecodeOptions& options = {});

/// The frame shown at each of `times` (s, on the video's clock): the frame whose presentation
/// time is within `tolerance_s` of it. Throws trajcat::Error naming `where`, the step, its
/// timestamp and the nearest frame time otherwise (a video shorter than its steps, a step off
/// the frame grid).
ImageStream frames_at(const DecodedVideo& video, const std::vector<double>& times,
                      double tolerance_s, const std::string& where);

}  // namespace trajcat::data
