#include "trajcat/nn/shape.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace trajcat::nn {

std::string shape_of(const at::Tensor& tensor) {
  if (!tensor.defined()) return "undefined";
  return fmt::format("[{}]", fmt::join(tensor.sizes(), ", "));
}

}  // namespace trajcat::nn
