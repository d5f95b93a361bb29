// ParquetFile: the public API over a backend. Turns decoded levels + values into rows: null
// checks, list offsets, and the conversions the typed read_* functions promise.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <utility>

#include "data/parquet_backend.h"
#include "trajcat/core/error.h"
#include "trajcat/data/parquet.h"

namespace trajcat::data {
namespace {

std::vector<uint8_t> read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail("'{}': no such parquet file", path);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) fail("'{}': cannot open", path);
  std::streamoff size = in.tellg();
  if (size < 0) fail("'{}': cannot determine the file size", path);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) fail("'{}': read failed", path);
  return bytes;
}

const char* kind_name(ParquetType type) {
  switch (type) {
    case ParquetType::kBoolean:
      return "BOOLEAN";
    case ParquetType::kInt32:
      return "INT32";
    case ParquetType::kInt64:
      return "INT64";
    case ParquetType::kInt96:
      return "INT96";
    case ParquetType::kFloat:
      return "FLOAT";
    case ParquetType::kDouble:
      return "DOUBLE";
    case ParquetType::kByteArray:
      return "BYTE_ARRAY";
    case ParquetType::kFixedLenByteArray:
      return "FIXED_LEN_BYTE_ARRAY";
  }
  return nullptr;
}

// Rows of a decoded list column: offsets[r]..offsets[r+1] index the values of row r.
std::vector<size_t> list_offsets(const ParquetBackend& file, const ParquetColumn& c,
                                 const DecodedColumn& d) {
  std::vector<size_t> offsets{0};
  size_t next_value = 0;
  for (int64_t i = 0; i < d.num_entries; ++i) {
    const int16_t rep = d.repetition[static_cast<size_t>(i)];
    const int def =
        d.definition.empty() ? c.max_definition_level : d.definition[static_cast<size_t>(i)];
    if (rep == 0) {
      if (i > 0) offsets.push_back(next_value);
      if (def < c.list_definition_level) {
        fail("'{}': column '{}': row {} is null, expected a list", file.path(), c.name,
             offsets.size() - 1);
      }
      if (def == c.list_definition_level) continue;  // empty list
    } else if (def <= c.list_definition_level) {
      fail("'{}': column '{}': row {} has corrupt levels", file.path(), c.name, offsets.size() - 1);
    }
    if (def < c.max_definition_level) {
      fail("'{}': column '{}': row {} holds a null element", file.path(), c.name,
           offsets.size() - 1);
    }
    ++next_value;
  }
  if (d.num_entries > 0) offsets.push_back(next_value);
  return offsets;
}

}  // namespace

std::string to_string(ParquetType type) {
  const char* name = kind_name(type);
  return name ? name : fmt::format("type {}", static_cast<int>(type));
}

bool arrow_parquet_available() {
#ifdef TRAJCAT_WITH_ARROW_PARQUET
  return true;
#else
  return false;
#endif
}

ParquetFile::ParquetFile(std::shared_ptr<const ParquetBackend> backend)
    : backend_(std::move(backend)) {}

ParquetFile ParquetFile::open(const std::string& path, ParquetBackendKind backend) {
  if (backend == ParquetBackendKind::kDefault) {
    backend = arrow_parquet_available() ? ParquetBackendKind::kArrow : ParquetBackendKind::kTrajcat;
  }
  if (backend == ParquetBackendKind::kArrow) {
#ifdef TRAJCAT_WITH_ARROW_PARQUET
    return ParquetFile(open_arrow_parquet(path));
#else
    fail("'{}': trajcat was built without Arrow parquet", path);
#endif
  }
  return ParquetFile(open_native_parquet(read_file_bytes(path), path));
}

ParquetFile ParquetFile::from_buffer(std::vector<uint8_t> bytes, const std::string& name) {
  return ParquetFile(open_native_parquet(std::move(bytes), name));
}

const std::string& ParquetFile::path() const { return backend_->path(); }
int64_t ParquetFile::num_rows() const { return backend_->num_rows(); }
int64_t ParquetFile::num_row_groups() const { return backend_->num_row_groups(); }
const std::vector<ParquetColumn>& ParquetFile::columns() const { return backend_->columns(); }

bool ParquetFile::has_column(const std::string& name) const {
  for (const ParquetColumn& c : columns()) {
    if (c.name == name || c.path == name) return true;
  }
  return false;
}

const ParquetColumn& ParquetFile::column(const std::string& name) const {
  for (const ParquetColumn& c : columns()) {
    if (c.name == name) return c;
  }
  for (const ParquetColumn& c : columns()) {
    if (c.path == name) return c;
  }
  std::string names;
  for (const ParquetColumn& c : columns()) names += (names.empty() ? "" : ", ") + c.name;
  fail("'{}': no column '{}' (columns: {})", path(), name, names);
}

namespace {

// Decodes a flat column and checks it has one non-null value per row.
DecodedColumn decode_flat(const ParquetBackend& file, const ParquetColumn& c,
                          std::initializer_list<ParquetType> types, const char* expected) {
  if (!c.unsupported.empty()) fail("'{}': column '{}': {}", file.path(), c.name, c.unsupported);
  if (c.max_repetition_level > 0) {
    fail("'{}': column '{}' is a list, expected a flat {} column", file.path(), c.name, expected);
  }
  bool ok = false;
  for (ParquetType t : types) ok = ok || t == c.type;
  if (!ok) {
    fail("'{}': column '{}' has type {}, expected {}", file.path(), c.name, to_string(c.type),
         expected);
  }
  DecodedColumn d = file.decode(c);
  if (d.num_entries != file.num_rows()) {
    fail("'{}': column '{}' holds {} values, the file has {} rows", file.path(), c.name,
         d.num_entries, file.num_rows());
  }
  for (size_t r = 0; r < d.definition.size(); ++r) {
    if (d.definition[r] < c.max_definition_level) {
      fail("'{}': column '{}': row {} is null", file.path(), c.name, r);
    }
  }
  if (static_cast<int64_t>(d.values.size()) != d.num_entries) {
    fail("'{}': column '{}' decoded {} values for {} rows", file.path(), c.name, d.values.size(),
         d.num_entries);
  }
  return d;
}

DecodedColumn decode_list(const ParquetBackend& file, const ParquetColumn& c,
                          std::initializer_list<ParquetType> types, const char* expected,
                          std::vector<size_t>* offsets) {
  if (!c.unsupported.empty()) fail("'{}': column '{}': {}", file.path(), c.name, c.unsupported);
  if (!c.is_list) {
    fail("'{}': column '{}' is not a list, expected a list of {}", file.path(), c.name, expected);
  }
  bool ok = false;
  for (ParquetType t : types) ok = ok || t == c.type;
  if (!ok) {
    fail("'{}': column '{}' has elements of type {}, expected {}", file.path(), c.name,
         to_string(c.type), expected);
  }
  DecodedColumn d = file.decode(c);
  if (static_cast<int64_t>(d.repetition.size()) != d.num_entries ||
      (c.max_definition_level > 0 && static_cast<int64_t>(d.definition.size()) != d.num_entries)) {
    fail("'{}': column '{}': decoded levels do not match its {} values", file.path(), c.name,
         d.num_entries);
  }
  *offsets = list_offsets(file, c, d);
  const int64_t rows = static_cast<int64_t>(offsets->size()) - 1;
  if (std::max<int64_t>(rows, 0) != file.num_rows()) {
    fail("'{}': column '{}' holds {} rows, the file has {}", file.path(), c.name,
         std::max<int64_t>(rows, 0), file.num_rows());
  }
  if (d.values.size() != offsets->back()) {
    fail("'{}': column '{}' decoded {} values, its levels say {}", file.path(), c.name,
         d.values.size(), offsets->back());
  }
  return d;
}

}  // namespace

Array2f ParquetFile::read_float_list_column(const std::string& name) const {
  const ParquetColumn& c = column(name);
  std::vector<size_t> offsets;
  DecodedColumn d = decode_list(*backend_, c, {ParquetType::kFloat, ParquetType::kDouble},
                                "FLOAT or DOUBLE", &offsets);
  const int64_t rows = num_rows();
  if (rows == 0) return Array2f();
  const size_t width = offsets[1] - offsets[0];
  for (int64_t r = 1; r < rows; ++r) {
    size_t w = offsets[static_cast<size_t>(r) + 1] - offsets[static_cast<size_t>(r)];
    if (w != width) {
      fail("'{}': column '{}': row {} has {} elements, row 0 has {} (expected a fixed length)",
           path(), c.name, r, w, width);
    }
  }
  Array2f out(rows, static_cast<int64_t>(width));
  for (size_t i = 0; i < d.values.reals.size(); ++i) {
    out.values[i] = static_cast<float>(d.values.reals[i]);
  }
  return out;
}

std::vector<int64_t> ParquetFile::read_int64_column(const std::string& name) const {
  DecodedColumn d = decode_flat(*backend_, column(name), {ParquetType::kInt32, ParquetType::kInt64},
                                "INT32 or INT64");
  return std::move(d.values.ints);
}

std::vector<double> ParquetFile::read_double_column(const std::string& name) const {
  DecodedColumn d = decode_flat(
      *backend_, column(name),
      {ParquetType::kFloat, ParquetType::kDouble, ParquetType::kInt32, ParquetType::kInt64},
      "FLOAT, DOUBLE, INT32 or INT64");
  if (!d.values.ints.empty())
    return std::vector<double>(d.values.ints.begin(), d.values.ints.end());
  return std::move(d.values.reals);
}

std::vector<bool> ParquetFile::read_bool_column(const std::string& name) const {
  DecodedColumn d = decode_flat(*backend_, column(name), {ParquetType::kBoolean}, "BOOLEAN");
  return std::vector<bool>(d.values.ints.begin(), d.values.ints.end());
}

std::vector<std::string> ParquetFile::read_string_column(const std::string& name) const {
  DecodedColumn d = decode_flat(*backend_, column(name),
                                {ParquetType::kByteArray, ParquetType::kFixedLenByteArray},
                                "BYTE_ARRAY or FIXED_LEN_BYTE_ARRAY");
  return std::move(d.values.bytes);
}

std::vector<std::vector<std::string>> ParquetFile::read_string_list_column(
    const std::string& name) const {
  std::vector<size_t> offsets;
  DecodedColumn d =
      decode_list(*backend_, column(name), {ParquetType::kByteArray}, "BYTE_ARRAY", &offsets);
  std::vector<std::vector<std::string>> out(static_cast<size_t>(num_rows()));
  for (size_t r = 0; r < out.size(); ++r) {
    for (size_t i = offsets[r]; i < offsets[r + 1]; ++i)
      out[r].push_back(std::move(d.values.bytes[i]));
  }
  return out;
}

}  // namespace trajcat::data
