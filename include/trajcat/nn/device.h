#pragma once
/// Where models run: `--device cpu` (the default), `cuda` (the current CUDA device) or
/// `cuda:N`. Models are built and checkpoints read on the CPU, then moved; archives are always
/// read onto the CPU first (nn/archive.h), so a checkpoint written from a GPU run loads on a
/// machine without one. Debian's libtorch-dev is CPU-only: CUDA needs a CUDA libtorch
/// (`cmake -DCMAKE_PREFIX_PATH=/path/to/libtorch`, docs/development.md).
#include <string>

#include <c10/core/Device.h>
#include <torch/nn/module.h>
#include <torch/optim/optimizer.h>

namespace trajcat::nn {

/// Parses a device name. Throws trajcat::Error naming `flag` (if not empty) for a name that is not
/// a device, a kind other than cpu and cuda, or a CUDA device this libtorch cannot use (a CPU-only
/// build, no GPU visible, an index beyond the visible count).
c10::Device parse_device(const std::string& name, const std::string& flag = "--device");

/// `t` on `device`: an undefined tensor stays undefined, one already there is not copied.
at::Tensor to_device(const at::Tensor& t, const c10::Device& device);

/// The device of a module's first parameter (CPU for a module without parameters).
c10::Device module_device(const torch::nn::Module& module);

/// Moves an optimizer's per-parameter state (AdamW's moments, the trainers' optimizer) to the
/// device of the parameter it belongs to, as after loading the state from an archive read onto
/// the CPU. Throws trajcat::Error for another optimizer's state on a parameter off the CPU.
void move_optimizer_state_to_parameters(torch::optim::Optimizer& optimizer);

}  // namespace trajcat::nn
