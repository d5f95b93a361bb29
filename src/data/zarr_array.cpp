#include "trajcat/data/zarr_array.h"
#include "trajcat/core/message_text.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <new>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "data/zarr_codecs.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using nlohmann::json;

// Largest assembled array accepted (output bytes), so a bogus shape fails instead of swapping.
constexpr int64_t kMaxArrayBytes = int64_t{1} << 35;

int64_t checked_product(const std::vector<int64_t>& dims, int64_t factor, int64_t limit,
                        const std::string& where, const char* what) {
  int64_t p = factor;
  for (int64_t d : dims) {
    TRAJCAT_CHECK(d == 0 || p <= limit / d, "'{}': {} is too large (over {} bytes)", where, what,
                  limit);
    p *= d;
  }
  return p;
}

std::vector<int64_t> parse_dims(const json& j, const char* field, int64_t min_value,
                                const std::string& where) {
  TRAJCAT_CHECK(j.contains(field), "'{}': missing field '{}'", where, field);
  const json& v = j.at(field);
  TRAJCAT_CHECK(v.is_array(), "'{}': field '{}' must be a list of integers, got {}", where, field,
                v.dump());
  std::vector<int64_t> dims;
  for (const json& e : v) {
    TRAJCAT_CHECK(e.is_number_integer() && e.get<int64_t>() >= min_value,
                  "'{}': field '{}' must hold integers >= {}, got {}", where, field, min_value,
                  v.dump());
    dims.push_back(e.get<int64_t>());
  }
  return dims;
}

ZarrDtype parse_dtype(const json& j, const std::string& where) {
  TRAJCAT_CHECK(j.contains("dtype"), "'{}': missing field 'dtype'", where);
  const json& v = j.at("dtype");
  TRAJCAT_CHECK(v.is_string(), "'{}': dtype {} is not supported (structured dtypes are not)", where,
                v.dump());
  ZarrDtype d;
  d.text = v.get<std::string>();
  const std::string& t = d.text;
  bool ok = t.size() == 3 && (t[0] == '<' || t[0] == '>' || t[0] == '|') && t[1] != '\0' &&
            std::strchr("fiub", t[1]) != nullptr && t[2] >= '1' && t[2] <= '8';
  if (ok) {
    d.kind = t[1];
    d.size = t[2] - '0';
    d.big_endian = t[0] == '>';
    ok = (d.size == 1 || d.size == 2 || d.size == 4 || d.size == 8) &&
         (d.kind != 'f' || d.size >= 4) && (d.kind != 'b' || d.size == 1) &&
         (t[0] != '|' || d.size == 1);
  }
  TRAJCAT_CHECK(ok,
                "'{}': dtype '{}' is not supported: expected <f4, <f8, <i1..<i8, <u1..<u8 or |b1 "
                "(either byte order)",
                where, t);
  return d;
}

ZarrCompressor parse_compressor(const json& j, const std::string& where) {
  if (!j.contains("compressor") || j.at("compressor").is_null()) return ZarrCompressor::kNone;
  const json& c = j.at("compressor");
  TRAJCAT_CHECK(c.is_object() && c.contains("id") && c.at("id").is_string(),
                "'{}': compressor must be null or an object with an 'id', got {}", where, c.dump());
  std::string id = c.at("id").get<std::string>();
  if (id == "blosc") return ZarrCompressor::kBlosc;
  if (id == "zlib") return ZarrCompressor::kZlib;
  if (id == "gzip") return ZarrCompressor::kGzip;
  if (id == "zstd") return ZarrCompressor::kZstd;
  fail("'{}': compressor '{}' is not supported: expected null, blosc, zlib, gzip or zstd", where,
       id);
}

void parse_fill(const json& j, ZarrArrayMeta& meta, const std::string& where) {
  if (!j.contains("fill_value") || j.at("fill_value").is_null()) return;  // read as 0
  const json& v = j.at("fill_value");
  char kind = meta.dtype.kind;
  if (kind == 'f') {
    if (v.is_number()) {
      meta.fill_float = v.get<double>();
      return;
    }
    if (v.is_string()) {
      std::string s = v.get<std::string>();
      if (s == "NaN") meta.fill_float = std::numeric_limits<double>::quiet_NaN();
      if (s == "Infinity") meta.fill_float = std::numeric_limits<double>::infinity();
      if (s == "-Infinity") meta.fill_float = -std::numeric_limits<double>::infinity();
      if (s == "NaN" || s == "Infinity" || s == "-Infinity") return;
    }
  } else if (kind == 'b') {
    if (v.is_boolean() || (v.is_number_integer() && (v == 0 || v == 1))) {
      meta.fill_int = v.is_boolean() ? v.get<bool>() : v.get<int64_t>();
      meta.fill_float = static_cast<double>(meta.fill_int);
      return;
    }
  } else if (v.is_number_integer() && (kind == 'i' || v.is_number_unsigned() || v >= 0)) {
    TRAJCAT_CHECK(!v.is_number_unsigned() ||
                      v.get<uint64_t>() <= uint64_t{std::numeric_limits<int64_t>::max()},
                  "'{}': fill_value {} is out of range", where, v.dump());
    meta.fill_int = v.get<int64_t>();
    meta.fill_float = static_cast<double>(meta.fill_int);
    return;
  }
  fail("'{}': fill_value {} does not fit dtype '{}'", where, v.dump(), meta.dtype.text);
}

std::string chunk_key(const std::vector<int64_t>& index, char separator) {
  if (index.empty()) return "0";
  std::string key;
  for (size_t d = 0; d < index.size(); ++d) {
    if (d > 0) key += separator;
    key += std::to_string(index[d]);
  }
  return key;
}

void byteswap_all(std::string& bytes, int size) {
  for (size_t i = 0; i + static_cast<size_t>(size) <= bytes.size();
       i += static_cast<size_t>(size)) {
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i),
                 bytes.begin() + static_cast<std::ptrdiff_t>(i) + size);
  }
}

template <typename S, typename T>
void convert_typed(const char* src, int64_t n, T* dst, const std::string& where) {
  for (int64_t i = 0; i < n; ++i) {
    if constexpr (std::is_same_v<S, bool>) {
      dst[i] = static_cast<T>(src[i] != 0);
    } else {
      S v;
      std::memcpy(&v, src + i * static_cast<int64_t>(sizeof(S)), sizeof(S));
      if constexpr (std::is_same_v<S, uint64_t> && std::is_same_v<T, int64_t>) {
        TRAJCAT_CHECK(v <= uint64_t{std::numeric_limits<int64_t>::max()},
                      "'{}': value {} does not fit int64", where, v);
      }
      dst[i] = static_cast<T>(v);
    }
  }
}

// Converts n stored elements (native byte order) at src to T.
template <typename T>
void convert_run(const ZarrDtype& dtype, const char* src, int64_t n, T* dst,
                 const std::string& where) {
  switch (dtype.kind * 16 + dtype.size) {
    case 'f' * 16 + 4:
      return convert_typed<float>(src, n, dst, where);
    case 'f' * 16 + 8:
      return convert_typed<double>(src, n, dst, where);
    case 'i' * 16 + 1:
      return convert_typed<int8_t>(src, n, dst, where);
    case 'i' * 16 + 2:
      return convert_typed<int16_t>(src, n, dst, where);
    case 'i' * 16 + 4:
      return convert_typed<int32_t>(src, n, dst, where);
    case 'i' * 16 + 8:
      return convert_typed<int64_t>(src, n, dst, where);
    case 'u' * 16 + 1:
      return convert_typed<uint8_t>(src, n, dst, where);
    case 'u' * 16 + 2:
      return convert_typed<uint16_t>(src, n, dst, where);
    case 'u' * 16 + 4:
      return convert_typed<uint32_t>(src, n, dst, where);
    case 'u' * 16 + 8:
      return convert_typed<uint64_t>(src, n, dst, where);
    case 'b' * 16 + 1:
      return convert_typed<bool>(src, n, dst, where);
  }
  fail("'{}': unsupported dtype '{}'", where, dtype.text);
}

// Steps a multi-index through [0, limit) in C order; false once it wraps around.
bool next_index(std::vector<int64_t>& index, const std::vector<int64_t>& limit) {
  for (size_t d = index.size(); d-- > 0;) {
    if (++index[d] < limit[d]) return true;
    index[d] = 0;
  }
  return false;
}

// Copies the in-bounds part of one decoded chunk into the C-order output.
template <typename T>
void place_chunk(const ZarrArrayMeta& meta, const std::vector<int64_t>& chunk_index,
                 const std::string& decoded, std::vector<T>& out, const std::string& where) {
  const size_t rank = meta.shape.size();
  if (rank == 0) return convert_run(meta.dtype, decoded.data(), 1, out.data(), where);
  std::vector<int64_t> origin(rank), extent(rank), chunk_stride(rank), array_stride(rank);
  for (size_t d = 0; d < rank; ++d) {
    origin[d] = chunk_index[d] * meta.chunks[d];
    extent[d] = std::min(meta.chunks[d], meta.shape[d] - origin[d]);
  }
  chunk_stride[rank - 1] = array_stride[rank - 1] = 1;
  for (size_t d = rank - 1; d-- > 0;) {
    chunk_stride[d] = chunk_stride[d + 1] * meta.chunks[d + 1];
    array_stride[d] = array_stride[d + 1] * meta.shape[d + 1];
  }
  // Iterate over the outer rank-1 dims of the chunk; the last dim is one contiguous run.
  std::vector<int64_t> outer_limit(extent.begin(), extent.end() - 1);
  std::vector<int64_t> p(rank - 1, 0);
  do {
    int64_t src = 0, dst = origin[rank - 1];
    for (size_t d = 0; d + 1 < rank; ++d) {
      src += p[d] * chunk_stride[d];
      dst += (origin[d] + p[d]) * array_stride[d];
    }
    convert_run(meta.dtype, decoded.data() + src * meta.dtype.size, extent[rank - 1],
                out.data() + dst, where);
  } while (next_index(p, outer_limit));
}

template <typename T>
ZarrArray<T> read_array(const std::string& array_dir) {
  ZarrArrayMeta meta = read_zarray_meta(array_dir);
  if constexpr (std::is_same_v<T, int64_t>) {
    TRAJCAT_CHECK(meta.dtype.kind != 'f',
                  "'{}': dtype '{}' is a float type, expected an integer array", array_dir,
                  meta.dtype.text);
  }
  const int64_t n = meta.num_elements();
  checked_product(meta.shape, sizeof(T), kMaxArrayBytes, array_dir, "array");
  ZarrArray<T> array;
  array.shape = meta.shape;
  T fill = meta.dtype.kind == 'i' || meta.dtype.kind == 'u' ? static_cast<T>(meta.fill_int)
                                                            : static_cast<T>(meta.fill_float);
  try {
    array.values.assign(static_cast<size_t>(n), fill);
  } catch (const std::bad_alloc&) {
    fail("'{}': out of memory allocating {} elements", array_dir, n);
  }
  if (n == 0) return array;

  const size_t rank = meta.shape.size();
  std::vector<int64_t> grid(rank), index(rank, 0);
  for (size_t d = 0; d < rank; ++d) grid[d] = (meta.shape[d] + meta.chunks[d] - 1) / meta.chunks[d];
  const int64_t chunk_bytes = meta.chunk_bytes();
  do {
    std::string path = array_dir + "/" + chunk_key(index, meta.dimension_separator);
    std::error_code ec;
    if (!std::filesystem::exists(path, ec) && rank > 1) {
      // Old NestedDirectoryStores wrote "0/0" chunks without recording dimension_separator.
      std::string other =
          array_dir + "/" + chunk_key(index, meta.dimension_separator == '.' ? '/' : '.');
      if (std::filesystem::exists(other, ec)) path = other;
    }
    if (!std::filesystem::exists(path, ec)) continue;  // missing chunk: fill_value
    std::string decoded = decode_zarr_chunk(meta.compressor, read_file(path), chunk_bytes, path);
    if (meta.dtype.big_endian && meta.dtype.size > 1) byteswap_all(decoded, meta.dtype.size);
    place_chunk(meta, index, decoded, array.values, path);
  } while (next_index(index, grid));
  return array;
}

}  // namespace

int64_t ZarrArrayMeta::num_elements() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

int64_t ZarrArrayMeta::chunk_bytes() const {
  int64_t n = dtype.size;
  for (int64_t d : chunks) n *= d;
  return n;
}

ZarrArrayMeta parse_zarray(const std::string& json_text, const std::string& where) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {
    fail("'{}': invalid JSON: {}", where, describe_json_error(e));
  }
  TRAJCAT_CHECK(j.is_object(), "'{}': expected a JSON object, got {}", where, j.type_name());
  if (j.contains("zarr_format")) {
    TRAJCAT_CHECK(j.at("zarr_format") == 2, "'{}': zarr_format {} is not supported, expected 2",
                  where, j.at("zarr_format").dump());
  }
  ZarrArrayMeta meta;
  meta.shape = parse_dims(j, "shape", 0, where);
  meta.chunks = parse_dims(j, "chunks", 1, where);
  TRAJCAT_CHECK(meta.chunks.size() == meta.shape.size(),
                "'{}': chunks has {} dimensions, shape has {}", where, meta.chunks.size(),
                meta.shape.size());
  meta.dtype = parse_dtype(j, where);
  checked_product(meta.shape, 1, std::numeric_limits<int64_t>::max(), where, "shape");
  checked_product(meta.chunks, meta.dtype.size, zarr_max_chunk_bytes(), where, "chunk");
  meta.compressor = parse_compressor(j, where);
  parse_fill(j, meta, where);
  std::string order = j.value("order", std::string("C"));
  TRAJCAT_CHECK(order == "C", "'{}': order '{}' is not supported, expected \"C\" (row-major)",
                where, order);
  if (j.contains("filters") && !j.at("filters").is_null()) {
    const json& f = j.at("filters");
    TRAJCAT_CHECK(f.is_array() && f.empty(), "'{}': filters {} are not supported, expected null",
                  where, f.dump());
  }
  if (j.contains("dimension_separator")) {
    const json& s = j.at("dimension_separator");
    TRAJCAT_CHECK(s == "." || s == "/",
                  "'{}': dimension_separator {} is not supported, expected \".\" or \"/\"", where,
                  s.dump());
    meta.dimension_separator = s.get<std::string>()[0];
  }
  return meta;
}

ZarrArrayMeta read_zarray_meta(const std::string& array_dir) {
  std::string path = array_dir + "/.zarray";
  return parse_zarray(read_file(path), path);
}

bool is_zarr_array(const std::string& dir) {
  std::error_code ec;
  return std::filesystem::is_regular_file(dir + "/.zarray", ec);
}

ZarrArray<float> read_zarr_array_f32(const std::string& array_dir) {
  return read_array<float>(array_dir);
}

ZarrArray<int64_t> read_zarr_array_i64(const std::string& array_dir) {
  return read_array<int64_t>(array_dir);
}

ZarrArray<uint8_t> read_zarr_array_u8(const std::string& array_dir) {
  const ZarrArrayMeta meta = read_zarray_meta(array_dir);
  TRAJCAT_CHECK(meta.dtype.kind == 'u' && meta.dtype.size == 1,
                "'{}': dtype '{}' is not 8-bit unsigned ('|u1')", array_dir, meta.dtype.text);
  return read_array<uint8_t>(array_dir);
}

}  // namespace trajcat::data
