#include "trajcat/policy/image_encoder.h"

#include <ATen/ATen.h>
#include <fmt/ranges.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/linear.h>

#include "trajcat/core/error.h"

namespace trajcat::policy {
namespace {

torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel, int64_t stride) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(kernel / 2));
}

/// Expected x and y of each softmax-normalized map: [B, M, h, w] → [B, 2M] (x0, y0, x1, ...).
at::Tensor spatial_softmax(const at::Tensor& maps) {
  const int64_t B = maps.size(0), M = maps.size(1), h = maps.size(2), w = maps.size(3);
  const at::Tensor p = at::softmax(maps.reshape({B, M, h * w}), 2).reshape({B, M, h, w});
  const at::Tensor xs = at::linspace(-1.0, 1.0, w, maps.options());
  const at::Tensor ys = at::linspace(-1.0, 1.0, h, maps.options());
  const at::Tensor x = (p.sum(2) * xs).sum(2);  // [B, M]
  const at::Tensor y = (p.sum(3) * ys).sum(2);
  return at::stack({x, y}, 2).reshape({B, 2 * M});
}

}  // namespace

ImageEncoderImpl::ImageEncoderImpl(const ImageEncoderOptions& o) : options_(o) {
  TRAJCAT_CHECK(
      o.crop >= 16 && o.channels >= 1 && o.features >= 4 && o.features % 2 == 0 && o.d_model >= 1,
      "image encoder: crop {} (≥ 16), channels {}, features {} (even, ≥ 4)", o.crop, o.channels,
      o.features);
  const int64_t F = o.features;
  convolutions_ = register_module(
      "convolutions",
      torch::nn::Sequential(conv(o.channels, F / 2, 5, 2), torch::nn::ReLU(), conv(F / 2, F, 3, 2),
                            torch::nn::ReLU(), conv(F, F, 3, 1), torch::nn::ReLU(),
                            conv(F, F, 3, 1), torch::nn::ReLU(), conv(F, F / 2, 1, 1)));
  head_ = register_module("head",
                          torch::nn::Sequential(torch::nn::Linear(F, o.d_model), torch::nn::GELU(),
                                                torch::nn::Linear(o.d_model, o.d_model)));
}

torch::Tensor ImageEncoderImpl::keypoints(const torch::Tensor& pixels) {
  const int64_t crop = options_.crop, C = options_.channels;
  TRAJCAT_CHECK(pixels.dim() == 2 && pixels.size(1) == crop * crop * C,
                "image encoder: pixels must be [B, {}·{}·{}], got {}", crop, crop, C,
                pixels.sizes().vec());
  const at::Tensor images =
      pixels.reshape({pixels.size(0), crop, crop, C}).permute({0, 3, 1, 2}).contiguous() - 0.5;
  return spatial_softmax(convolutions_->forward(images));
}

torch::Tensor ImageEncoderImpl::forward(const torch::Tensor& pixels) {
  return head_->forward(keypoints(pixels));
}

}  // namespace trajcat::policy
