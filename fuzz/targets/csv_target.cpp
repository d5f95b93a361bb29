#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/data/csv_dataset.h"

namespace trajcat::fuzz {

int csv(const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/fuzz.csv";
  write_bytes(path, std::string(reinterpret_cast<const char*>(data), size));
  for (double fs : {0.0, 10.0}) {
    try {
      data::LoadOptions o;
      o.fs = fs;
      o.require_rate = fs > 0;
      o.check_finite = fs > 0;
      (void)data::read_csv(path, o);
    } catch (const Error&) {
    }
  }
  return 0;
}

}  // namespace trajcat::fuzz
