#include <filesystem>

#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/data/zarr_array.h"

namespace trajcat::fuzz {

/// Input: a .zarray and the bytes of its first chunk, split at kSeparator. The chunk is stored
/// under the name of the first chunk for ranks 1 and 2 ("0", "0.0"); others read fill values.
int zarr(const uint8_t* data, size_t size) {
  const std::vector<std::string> parts = split_input(data, size, 2);
  const std::string dir = scratch_dir() + "/zarr";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  write_bytes(dir + "/.zarray", parts[0]);
  write_bytes(dir + "/0", parts[1]);
  write_bytes(dir + "/0.0", parts[1]);
  try {
    data::ZarrArrayMeta meta = data::parse_zarray(parts[0], dir + "/.zarray");
    // Arrays beyond 64 MiB are legitimate but make the fuzzer measure memory, not parsing.
    if (meta.num_elements() > (int64_t{16} << 20)) return 0;
    if (meta.dtype.kind == 'f') {
      (void)data::read_zarr_array_f32(dir);
    } else {
      (void)data::read_zarr_array_i64(dir);
    }
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
