#pragma once
/// A torch::nn::Linear applied through at::linear: x [..., in] → [..., out].
///
/// libtorch 1.13's C++ module (torch::nn::functional::linear) runs a 3-D input as matmul and
/// then adds the bias in a second pass; at::linear, which Python's nn.Linear calls, folds a
/// contiguous 3-D input into one addmm. Same parameters, same result up to rounding.

#include <ATen/ATen.h>
#include <torch/nn/modules/linear.h>

namespace trajcat::nn {

inline at::Tensor linear(const torch::nn::Linear& layer, const at::Tensor& x) {
  return at::linear(x, layer->weight, layer->bias);
}

}  // namespace trajcat::nn
