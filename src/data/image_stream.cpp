#include "trajcat/data/image_stream.h"

#include <cstring>

#include <fmt/format.h>

#include "trajcat/core/error.h"

namespace trajcat::data {

bool is_image_shape(const std::vector<int64_t>& shape) {
  return shape.size() == 4 && shape[0] >= 0 && shape[1] >= 1 && shape[2] >= 1 && shape[3] >= 1 &&
         shape[3] <= 4;
}

std::string shape_text(const ImageStream& stream) {
  return fmt::format("[{}, {}, {}, {}]", stream.frames, stream.height, stream.width,
                     stream.channels);
}

void check_image_stream(const ImageStream& stream, const std::string& where,
                        const std::string& name) {
  TRAJCAT_CHECK(stream.frames >= 0 && stream.height >= 1 && stream.width >= 1 &&
                    stream.channels >= 1 && stream.channels <= 4,
                "{}: image stream '{}' has shape {} (expected [T, H, W, C] with H, W >= 1 and "
                "C in 1..4)",
                where, name, shape_text(stream));
  TRAJCAT_CHECK(stream.pixels.size() == static_cast<size_t>(stream.frames * stream.frame_bytes()),
                "{}: image stream '{}' of shape {} holds {} bytes, expected {}", where, name,
                shape_text(stream), stream.pixels.size(), stream.frames * stream.frame_bytes());
}

ImageStream slice_frames(const ImageStream& stream, int64_t begin, int64_t end) {
  TRAJCAT_ASSERT(begin >= 0 && begin <= end && end <= stream.frames);
  ImageStream out;
  out.frames = end - begin;
  out.height = stream.height;
  out.width = stream.width;
  out.channels = stream.channels;
  out.pixels.assign(stream.frame(begin), stream.frame(end));
  return out;
}

ImageStream pick_frames(const ImageStream& stream, const std::vector<int64_t>& indices) {
  ImageStream out(static_cast<int64_t>(indices.size()), stream.height, stream.width,
                  stream.channels);
  const auto bytes = static_cast<size_t>(stream.frame_bytes());
  for (size_t k = 0; k < indices.size(); ++k) {
    TRAJCAT_ASSERT(indices[k] >= 0 && indices[k] < stream.frames);
    if (bytes > 0) std::memcpy(out.frame(static_cast<int64_t>(k)), stream.frame(indices[k]), bytes);
  }
  return out;
}

}  // namespace trajcat::data
