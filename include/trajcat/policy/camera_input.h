#pragma once
/// Camera frames as policy input: the square crop an image encoder sees, as floats in [0, 1]
/// (row-major HWC), appended after the normalized low-dimensional observation in a model input
/// row (PolicyConfig::input_dim). Training crops at random offsets (augmentation, as robomimic
/// and Diffusion Policy do); run time crops the centre. No torch dependency.
#include <cstdint>
#include <vector>

#include "trajcat/data/episode.h"
#include "trajcat/policy/observation.h"
#include "trajcat/policy/policy_config.h"

namespace trajcat::policy {

/// Where a crop of edge `crop` starts inside a height × width frame.
struct CropOffset {
  int64_t top = 0;
  int64_t left = 0;
};

/// The centred crop (run time).
CropOffset centre_crop(const CameraStream& camera, int64_t crop);
/// A crop drawn uniformly from every position, from a stateless hash of (seed, step, row): the
/// same for every rank and after a resume.
CropOffset random_crop(const CameraStream& camera, int64_t crop, uint64_t seed, int64_t step,
                       int64_t row);

/// Writes crop × crop × C floats in [0, 1] of an 8-bit HWC `frame` starting at `at`.
void crop_frame(const uint8_t* frame, const CameraStream& camera, int64_t crop, CropOffset at,
                float* out);
/// The same from a float frame of values 0..255 (an ObservationMap stream); throws
/// trajcat::Error naming the camera when a value is NaN or outside [0, 255].
void crop_frame(const float* frame, const CameraStream& camera, int64_t crop, CropOffset at,
                float* out);

/// The cameras of `config` from a live observation: each stream's H·W·C values (0..255, HWC)
/// centre-cropped, appended to `row`. Throws trajcat::Error naming the camera when the stream
/// is missing or has another size.
void append_camera_inputs(const ObservationMap& obs, const PolicyConfig& config,
                          std::vector<float>& row);

/// The camera streams named in `names` (an image stream name, or a camera name whose
/// "<camera>_image" stream exists) with their frame shapes from `episode`. Throws trajcat::Error
/// naming the episode and listing its image streams when one is missing.
std::vector<CameraStream> select_cameras(const data::Episode& episode,
                                         const std::vector<std::string>& names);

/// The proprioceptive streams of `episode` (names containing "eef_", "gripper" or "joint_pos"):
/// what an image policy reads beside its cameras by default — no object poses, which no real
/// robot observes.
std::vector<ObsStream> proprioceptive_streams(const data::Episode& episode);

/// Float frame of an 8-bit image, values 0..255: how a camera image travels in an
/// ObservationMap (sim closed loop, serving).
std::vector<float> frame_values(const std::vector<uint8_t>& rgb);

}  // namespace trajcat::policy
