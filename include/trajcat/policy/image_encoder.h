#pragma once
/// The image encoder of a camera policy: one per camera, trained from scratch with the policy.
/// A small CNN (5×5 stride-2, 3×3 stride-2, two 3×3 stride-1 convolutions with ReLU; widths
/// F/2, F, F, F for image_features F), a 1×1 convolution to F/2 keypoint maps, a spatial
/// softmax (each map's expected x and y in [-1, 1], as robomimic and Diffusion Policy pool
/// their visual features) and an MLP to one d_model token. Spatial softmax keeps where things
/// are, which a manipulation policy needs, with F numbers instead of a feature map.
#include <cstdint>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/pimpl.h>

namespace trajcat::policy {

struct ImageEncoderOptions {
  int64_t crop = 0;       ///< input edge in pixels (square)
  int64_t channels = 3;   ///< C
  int64_t features = 32;  ///< F: conv width; F / 2 keypoints give F coordinates
  int64_t d_model = 128;  ///< the token width
};

class ImageEncoderImpl : public torch::nn::Module {
 public:
  explicit ImageEncoderImpl(const ImageEncoderOptions& options);
  /// pixels [B, crop · crop · C] in [0, 1], row-major HWC → token [B, d_model].
  torch::Tensor forward(const torch::Tensor& pixels);
  /// The keypoint coordinates [B, F] (x, y of each map), for tests and inspection.
  torch::Tensor keypoints(const torch::Tensor& pixels);

 private:
  ImageEncoderOptions options_;
  torch::nn::Sequential convolutions_{nullptr};
  torch::nn::Sequential head_{nullptr};
};
TORCH_MODULE(ImageEncoder);

}  // namespace trajcat::policy
