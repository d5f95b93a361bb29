#pragma once
/// libtorch archives as bytes, for checkpoint sections (core/checkpoint_file.h): module
/// parameters and optimizer state in, verified archives out.
#include <string>

#include <torch/nn/module.h>
#include <torch/optim/optimizer.h>
#include <torch/serialize/input-archive.h>

namespace trajcat::nn {

/// The serialized archive of a module's parameters and buffers.
std::string archive_bytes(const torch::nn::Module& module);
/// The serialized archive of an optimizer's state.
std::string archive_bytes(const torch::optim::Optimizer& optimizer);

/// Parses archive bytes, every tensor onto the CPU (an archive written from a GPU run too; move
/// the module afterwards, nn/device.h); a malformed archive is a trajcat::Error naming `where`
/// (the checkpoint file) and `section`.
torch::serialize::InputArchive read_archive(const std::string& bytes, const std::string& where,
                                            const std::string& section);

}  // namespace trajcat::nn
