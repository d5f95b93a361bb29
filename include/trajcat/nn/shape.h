#pragma once
/// Small helpers for the shape checks every nn/codec entry point does before touching libtorch,
/// so a wrong input is a trajcat::Error naming what was expected and what came, not a c10::Error.

#include <string>

#include <ATen/core/Tensor.h>

namespace trajcat::nn {

/// "[2, 16, 3]" for a defined tensor, "undefined" otherwise.
std::string shape_of(const at::Tensor& tensor);

}  // namespace trajcat::nn
