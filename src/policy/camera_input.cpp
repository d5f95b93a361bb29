#include "trajcat/policy/camera_input.h"

#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "trajcat/core/error.h"

namespace trajcat::policy {
namespace {

uint64_t mix(uint64_t x) {  // splitmix64's finalizer
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

template <typename T>
void copy_crop(const T* frame, const CameraStream& camera, int64_t crop, CropOffset at,
               float* out) {
  TRAJCAT_ASSERT(at.top >= 0 && at.left >= 0 && at.top + crop <= camera.height &&
                 at.left + crop <= camera.width);
  const int64_t C = camera.channels;
  for (int64_t y = 0; y < crop; ++y) {
    const T* src = frame + ((at.top + y) * camera.width + at.left) * C;
    for (int64_t k = 0; k < crop * C; ++k) *out++ = static_cast<float>(src[k]) * (1.0f / 255.0f);
  }
}

}  // namespace

CropOffset centre_crop(const CameraStream& camera, int64_t crop) {
  return {(camera.height - crop) / 2, (camera.width - crop) / 2};
}

CropOffset random_crop(const CameraStream& camera, int64_t crop, uint64_t seed, int64_t step,
                       int64_t row) {
  const uint64_t h = mix(mix(mix(seed) ^ static_cast<uint64_t>(step)) ^ static_cast<uint64_t>(row));
  const auto rows = static_cast<uint64_t>(camera.height - crop + 1);
  const auto cols = static_cast<uint64_t>(camera.width - crop + 1);
  return {static_cast<int64_t>(h % rows), static_cast<int64_t>((h / rows) % cols)};
}

void crop_frame(const uint8_t* frame, const CameraStream& camera, int64_t crop, CropOffset at,
                float* out) {
  copy_crop(frame, camera, crop, at, out);
}

void crop_frame(const float* frame, const CameraStream& camera, int64_t crop, CropOffset at,
                float* out) {
  const int64_t n = camera.height * camera.width * camera.channels;
  for (int64_t k = 0; k < n; ++k) {
    TRAJCAT_CHECK(std::isfinite(frame[k]) && frame[k] >= 0.0f && frame[k] <= 255.0f,
                  "camera '{}' pixel value {} is {} (expected 0..255)", camera.name, k, frame[k]);
  }
  copy_crop(frame, camera, crop, at, out);
}

void append_camera_inputs(const ObservationMap& obs, const PolicyConfig& config,
                          std::vector<float>& row) {
  for (const CameraStream& camera : config.cameras) {
    auto it = obs.find(camera.name);
    TRAJCAT_CHECK(it != obs.end(), "observation has no camera stream '{}' (the policy sees it)",
                  camera.name);
    const int64_t want = camera.height * camera.width * camera.channels;
    TRAJCAT_CHECK(static_cast<int64_t>(it->second.size()) == want,
                  "camera '{}' has {} values, the policy expects {}×{}×{} = {}", camera.name,
                  it->second.size(), camera.height, camera.width, camera.channels, want);
    const int64_t crop = config.crop_of(camera);
    const size_t at = row.size();
    row.resize(at + static_cast<size_t>(crop * crop * camera.channels));
    crop_frame(it->second.data(), camera, crop, centre_crop(camera, crop), row.data() + at);
  }
}

std::vector<CameraStream> select_cameras(const data::Episode& episode,
                                         const std::vector<std::string>& names) {
  std::vector<CameraStream> cameras;
  for (const std::string& name : names) {
    auto it = episode.images.find(name);
    if (it == episode.images.end()) it = episode.images.find(name + "_image");
    if (it == episode.images.end()) {
      std::vector<std::string> have;
      for (const auto& [stream, frames] : episode.images) have.push_back(stream);
      fail("{}: no camera stream '{}' (image streams: {})", episode.where(), name,
           have.empty() ? std::string("none; record them with sim collect --cameras")
                        : fmt::format("{}", fmt::join(have, ", ")));
    }
    cameras.push_back({it->first, it->second.height, it->second.width, it->second.channels});
  }
  return cameras;
}

std::vector<ObsStream> proprioceptive_streams(const data::Episode& episode) {
  std::vector<ObsStream> streams;
  for (const auto& [name, values] : episode.observations) {
    const bool robot = name.find("eef_") != std::string::npos ||
                       name.find("gripper") != std::string::npos ||
                       name.find("joint_pos") != std::string::npos;
    if (robot) streams.push_back({name, values.cols});
  }
  TRAJCAT_CHECK(!streams.empty(),
                "{}: no proprioceptive stream (eef_*, gripper*, joint_pos) for an image policy; "
                "name them with --obs",
                episode.where());
  return streams;
}

std::vector<float> frame_values(const std::vector<uint8_t>& rgb) {
  return std::vector<float>(rgb.begin(), rgb.end());
}

}  // namespace trajcat::policy
