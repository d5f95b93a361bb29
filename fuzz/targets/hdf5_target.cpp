#include <cstdlib>

#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace trajcat::fuzz {

/// The product path: read_hdf5 reads in an isolated child process, so libhdf5's own crashes on
/// corrupt files become errors here; the parent's code (fork, pipe, decode_dataset) is what
/// must never fail. Observations on, a rate given for layouts that record none.
int hdf5(const uint8_t* data, size_t size) {
  // libhdf5 loops forever on some corrupt files; the isolated reader stops it after this long
  // (the product default is a minute and more, too long for a fuzzer's per-input timeout).
  static const bool timeout_set = ::setenv("TRAJCAT_HDF5_TIMEOUT_S", "2", 0) == 0;
  (void)timeout_set;
  const std::string path = scratch_dir() + "/fuzz.hdf5";
  write_bytes(path, std::string(reinterpret_cast<const char*>(data), size));
  try {
    data::LoadOptions o;
    o.fs = 20.0;
    (void)data::read_hdf5(path, o);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
