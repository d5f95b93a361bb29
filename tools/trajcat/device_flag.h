#pragma once
/// --device for the commands that run a model (train-tokenizer, train-policy, encode, decode,
/// eval-recon, eval): "cpu" (default), "cuda" or "cuda:N" (nn/device.h). Checked as the command
/// line is parsed, like the flags of flag_checks.h: a device this libtorch cannot use (CUDA in
/// a CPU-only build) is one error line and exit status 1 before any work.
#include <string>

#include <CLI/CLI.hpp>

namespace trajcat::cli {

void add_device_flag(CLI::App& cmd, std::string& device);

}  // namespace trajcat::cli
