#pragma once
/// Reading one zarr v2 array (a directory holding `.zarray` and chunk files) into memory.
///
///   ZarrArray<float> a = read_zarr_array_f32("pusht.zarr/data/action");  // shape {25650, 2}
///   float x = a.values[t * a.shape[1] + d];                                // C order
///
/// Supported: dtypes "<f4" "<f8" "<i1".."<i8" "<u1".."<u8" "|b1" (either byte order; '>' is
/// byte-swapped), compressor null / blosc (any inner codec libblosc has) / zlib / gzip / zstd,
/// filters null, order "C", dimension_separator "." or "/", fill_value a number, true/false,
/// "NaN" / "Infinity" / "-Infinity" or null (read as 0). A missing chunk file holds fill_value
/// (a chunk under the other separator, "0/0" for "0.0", is used when present, as old nested
/// stores did not record dimension_separator); edge chunks are stored full size and cropped.
/// Everything else, and every malformed or truncated file, is a trajcat::Error naming the array and
/// the chunk file.

#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::data {

/// Element type parsed from a `.zarray` dtype string such as "<f4", "|u1", ">i8".
struct ZarrDtype {
  char kind = 'f';          ///< 'f' float, 'i' signed int, 'u' unsigned int, 'b' bool
  int size = 4;             ///< bytes per element: 1, 2, 4 or 8 (floats: 4 or 8)
  bool big_endian = false;  ///< '>' byte order (swapped on read)
  std::string text;         ///< as written in `.zarray`
};

enum class ZarrCompressor { kNone, kBlosc, kZlib, kGzip, kZstd };

/// Metadata of a zarr v2 array, from its `.zarray`.
struct ZarrArrayMeta {
  std::vector<int64_t> shape;   ///< array shape; rank 0 allowed (one element)
  std::vector<int64_t> chunks;  ///< chunk shape, same rank as shape, every entry ≥ 1
  ZarrDtype dtype;
  ZarrCompressor compressor = ZarrCompressor::kNone;
  double fill_float = 0.0;  ///< fill_value as a double (NaN / ±Inf allowed)
  int64_t fill_int = 0;     ///< fill_value exactly, for integer and bool dtypes
  char dimension_separator = '.';

  int64_t num_elements() const;  ///< product of shape
  int64_t chunk_bytes() const;   ///< bytes of one decoded chunk: product of chunks × dtype size
};

/// An N-d array read whole: values in C (row-major) order, values.size() == product of shape.
template <typename T>
struct ZarrArray {
  std::vector<int64_t> shape;
  std::vector<T> values;
};

/// Parses `.zarray` JSON text. `where` (the `.zarray` path) leads every error message.
/// Throws trajcat::Error on bad JSON, a missing/ill-typed field or anything unsupported.
ZarrArrayMeta parse_zarray(const std::string& json_text, const std::string& where);

/// Reads and parses `<array_dir>/.zarray`.
ZarrArrayMeta read_zarray_meta(const std::string& array_dir);

/// True when `dir` holds a `.zarray` file.
bool is_zarr_array(const std::string& dir);

/// Reads the whole array, converting every element to float32.
ZarrArray<float> read_zarr_array_f32(const std::string& array_dir);

/// Reads the whole array as int64. Integer and bool dtypes only (a float dtype is an error, as
/// is a uint64 value above INT64_MAX).
ZarrArray<int64_t> read_zarr_array_i64(const std::string& array_dir);

/// Reads a '|u1' array (camera frames) as bytes; another dtype is an error.
ZarrArray<uint8_t> read_zarr_array_u8(const std::string& array_dir);

}  // namespace trajcat::data
