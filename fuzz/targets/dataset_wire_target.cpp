#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_wire.h"

namespace trajcat::fuzz {

int dataset_wire(const uint8_t* data, size_t size) {
  try {
    (void)data::decode_dataset(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
