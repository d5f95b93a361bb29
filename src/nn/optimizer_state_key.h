#pragma once
/// The key libtorch 1.13's optimizers file a parameter's state under (private to trajcat_nn:
/// the fused AdamW step and moving loaded state to the parameters' device).
#include <string>

#include <ATen/core/Tensor.h>
#include <c10/util/string_utils.h>

namespace trajcat::nn {

inline std::string optimizer_state_key(const at::Tensor& parameter) {
  return c10::guts::to_string(parameter.unsafeGetTensorImpl());
}

}  // namespace trajcat::nn
