#include <nlohmann/json.hpp>

#include "fuzz/targets.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::fuzz {

int checkpoint(const uint8_t* data, size_t size) {
  try {
    CheckpointReader r = CheckpointReader::from_bytes(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.ckpt");
    for (const std::string& name : r.names()) {
      try {
        (void)r.json(name).dump();
      } catch (const Error&) {
      }
      try {
        (void)r.blob(name).size();
      } catch (const Error&) {
      }
    }
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
