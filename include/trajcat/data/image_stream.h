#pragma once
/// A stream of 8-bit camera frames, one per time step: the storage type of image observations
/// (robomimic's obs/<camera>_image, the PushT zarr `img` array, decoded LeRobot videos).
/// Layout [T, H, W, C] row-major uint8, top image row first, channels interleaved (C = 3 for
/// RGB, 1 for grey). No torch dependency, like Array2f.

#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/core/internal_assert.h"

namespace trajcat::data {

struct ImageStream {
  int64_t frames = 0;
  int64_t height = 0;
  int64_t width = 0;
  int64_t channels = 0;
  std::vector<uint8_t> pixels;  ///< frames · height · width · channels bytes

  ImageStream() = default;
  /// A black stream of the given shape.
  ImageStream(int64_t frames_, int64_t height_, int64_t width_, int64_t channels_)
      : frames(frames_),
        height(height_),
        width(width_),
        channels(channels_),
        pixels(static_cast<size_t>(frames_ * height_ * width_ * channels_), 0) {}

  /// Bytes of one frame: height · width · channels.
  int64_t frame_bytes() const { return height * width * channels; }
  /// Start of frame t; t in [0, frames] (frames: the end of the buffer).
  uint8_t* frame(int64_t t) {
    TRAJCAT_ASSERT(t >= 0 && t <= frames);
    return pixels.data() + t * frame_bytes();
  }
  const uint8_t* frame(int64_t t) const {
    TRAJCAT_ASSERT(t >= 0 && t <= frames);
    return pixels.data() + t * frame_bytes();
  }
  bool empty() const { return frames == 0; }
};

/// True for a stored array shape that holds frames: [T, H, W, C] with H, W ≥ 1 and C in 1..4
/// (how the readers tell camera streams from other 4-D data).
bool is_image_shape(const std::vector<int64_t>& shape);

/// "[T, H, W, C]" for messages.
std::string shape_text(const ImageStream& stream);

/// Throws trajcat::Error naming `where` and `name` unless the shape is positive (C in 1..4)
/// and the buffer holds exactly frames · frame_bytes() bytes.
void check_image_stream(const ImageStream& stream, const std::string& where,
                        const std::string& name);

/// Frames [begin, end) as a new stream; bounds are the caller's invariant.
ImageStream slice_frames(const ImageStream& stream, int64_t begin, int64_t end);

/// The frames at `indices` (each in [0, frames)), in that order: nearest-frame resampling,
/// since a pixel blend of two frames is no frame a camera saw.
ImageStream pick_frames(const ImageStream& stream, const std::vector<int64_t>& indices);

}  // namespace trajcat::data
