#include "device_flag.h"

#include "trajcat/core/error.h"
#include "trajcat/nn/device.h"

namespace trajcat::cli {

void add_device_flag(CLI::App& cmd, std::string& device) {
  cmd.add_option("--device", device, "where the model runs: cpu, cuda or cuda:N (a CUDA libtorch)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& name) {
            try {
              nn::parse_device(name, "");  // CLI11 puts the flag's name in front
              return std::string();
            } catch (const Error& e) {
              return std::string(e.what());
            }
          },
          "DEVICE"));
}

}  // namespace trajcat::cli
