#include "fuzz/targets.h"
#include "trajcat/core/error.h"
#include "trajcat/data/parquet.h"

namespace trajcat::fuzz {

int parquet(const uint8_t* data, size_t size) {
  try {
    data::ParquetFile file =
        data::ParquetFile::from_buffer(std::vector<uint8_t>(data, data + size), "fuzz.parquet");
    for (const data::ParquetColumn& c : file.columns()) {
      // Every reader on every column: the wrong type must be an error too.
      try {
        (void)file.read_float_list_column(c.name);
      } catch (const Error&) {
      }
      try {
        (void)file.read_int64_column(c.name);
      } catch (const Error&) {
      }
      try {
        (void)file.read_double_column(c.name);
      } catch (const Error&) {
      }
      try {
        (void)file.read_bool_column(c.name);
      } catch (const Error&) {
      }
      try {
        (void)file.read_string_column(c.name);
      } catch (const Error&) {
      }
      try {
        (void)file.read_string_list_column(c.name);
      } catch (const Error&) {
      }
    }
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
