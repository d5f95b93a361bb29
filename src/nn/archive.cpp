#include "trajcat/nn/archive.h"

#include <sstream>

#include <torch/serialize/output-archive.h>

#include "trajcat/core/error.h"

namespace trajcat::nn {
namespace {

template <typename Saveable>
std::string bytes_of(const Saveable& object) {
  torch::serialize::OutputArchive archive;
  object.save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

}  // namespace

std::string archive_bytes(const torch::nn::Module& module) { return bytes_of(module); }

std::string archive_bytes(const torch::optim::Optimizer& optimizer) { return bytes_of(optimizer); }

torch::serialize::InputArchive read_archive(const std::string& bytes, const std::string& where,
                                            const std::string& section) {
  torch::serialize::InputArchive archive;
  try {
    std::istringstream in(bytes);
    archive.load_from(in, c10::Device(c10::kCPU));  // GPU-written tensors too (nn/device.h)
  } catch (const c10::Error& e) {
    fail("checkpoint '{}': section '{}' is not a readable libtorch archive: {}", where, section,
         e.what_without_backtrace());
  }
  return archive;
}

}  // namespace trajcat::nn
