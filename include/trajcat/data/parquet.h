#pragma once
/// A small Parquet reader for the subset robot-learning datasets (LeRobot) use.
///
///   ParquetFile f = ParquetFile::open("data/chunk-000/episode_000000.parquet");
///   Array2f actions = f.read_float_list_column("action");      // [num_rows, 26]
///   std::vector<int64_t> frames = f.read_int64_column("frame_index");
///
/// trajcat's own decoder (always built) supports: physical types BOOLEAN, INT32, INT64, FLOAT,
/// DOUBLE, BYTE_ARRAY, FIXED_LEN_BYTE_ARRAY; data pages v1 and v2 and dictionary pages;
/// encodings PLAIN, PLAIN_DICTIONARY / RLE_DICTIONARY (and RLE for booleans); RLE/bit-packed
/// hybrid levels; codecs UNCOMPRESSED, SNAPPY, GZIP, ZSTD; flat (required / optional) columns
/// and columns with one level of repetition (the 3-level LIST group, legacy 2-level lists).
/// Anything else (INT96, DELTA_* or BYTE_STREAM_SPLIT encodings, LZ4 / BROTLI / LZO codecs,
/// lists of lists) is reported, when that column is read, as a trajcat::Error naming the file,
/// the column and the unsupported feature. Malformed files throw trajcat::Error: every size and
/// offset is checked against the file and allocations are bounded by what the file can encode.
///
/// Where CMake finds Arrow's parquet (TRAJCAT_WITH_ARROW_PARQUET), ParquetFile can decode
/// through Arrow instead; the API and the results are the same.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trajcat/data/array.h"

namespace trajcat::data {

/// Parquet physical types (values of parquet-format's `Type` enum).
enum class ParquetType : int {
  kBoolean = 0,
  kInt32 = 1,
  kInt64 = 2,
  kInt96 = 3,
  kFloat = 4,
  kDouble = 5,
  kByteArray = 6,
  kFixedLenByteArray = 7,
};

/// "BOOLEAN", "INT32", ...; "type N" for a value outside the enum.
std::string to_string(ParquetType type);

/// One leaf column of a file's schema.
struct ParquetColumn {
  /// Name used to look the column up: the top-level field for a LIST group ("action",
  /// "observation.state", "data/chunk_index"), else the dotted leaf path.
  std::string name;
  std::string path;  ///< dotted leaf path, e.g. "action.list.element"
  ParquetType type = ParquetType::kInt32;
  int type_length = 0;  ///< bytes per value of a FIXED_LEN_BYTE_ARRAY
  int max_definition_level = 0;
  int max_repetition_level = 0;
  bool is_list = false;           ///< one level of repetition: one list per row
  int list_definition_level = 0;  ///< lists: levels below this are null rows, equal = empty list
  int index = 0;                  ///< position among the file's leaf columns
  std::string unsupported;        ///< non-empty: why this column cannot be read (e.g. nesting)
};

/// Which decoder backs a ParquetFile.
enum class ParquetBackendKind {
  kDefault,  ///< Arrow where trajcat was built with it, otherwise trajcat's own
  kTrajcat,  ///< trajcat's own decoder (always available)
  kArrow,    ///< Arrow's parquet; trajcat::Error when not built with it
};

/// True when trajcat was built with Arrow's parquet (TRAJCAT_WITH_ARROW_PARQUET).
bool arrow_parquet_available();

class ParquetBackend;

/// An opened Parquet file: footer metadata decoded, columns decoded on demand. Cheap to copy
/// (shares the decoded metadata and file bytes). Every read_* throws trajcat::Error naming the
/// file and column when the column is missing, of the wrong type, holds nulls, or is corrupt.
class ParquetFile {
 public:
  /// Reads the file at `path` and decodes its footer.
  static ParquetFile open(const std::string& path,
                          ParquetBackendKind backend = ParquetBackendKind::kDefault);
  /// Decodes a file held in memory with trajcat's own decoder; `name` is used in messages.
  static ParquetFile from_buffer(std::vector<uint8_t> bytes, const std::string& name);

  const std::string& path() const;
  int64_t num_rows() const;
  int64_t num_row_groups() const;
  /// Every leaf column, in schema order.
  const std::vector<ParquetColumn>& columns() const;
  bool has_column(const std::string& name) const;
  /// Looks a column up by name (or dotted path); throws listing the available names.
  const ParquetColumn& column(const std::string& name) const;

  /// A list<float> (or list<double>, narrowed) column whose every row has the same length W:
  /// Array2f [num_rows, W]. Null rows, null elements or rows of other lengths are errors.
  Array2f read_float_list_column(const std::string& name) const;
  /// A flat INT32 / INT64 column: [num_rows]. Nulls are errors.
  std::vector<int64_t> read_int64_column(const std::string& name) const;
  /// A flat FLOAT / DOUBLE / INT32 / INT64 column converted to double: [num_rows].
  std::vector<double> read_double_column(const std::string& name) const;
  /// A flat BOOLEAN column: [num_rows].
  std::vector<bool> read_bool_column(const std::string& name) const;
  /// A flat BYTE_ARRAY / FIXED_LEN_BYTE_ARRAY column: [num_rows] byte strings.
  std::vector<std::string> read_string_column(const std::string& name) const;
  /// A list<string> column (rows may differ in length; null rows are errors): [num_rows].
  std::vector<std::vector<std::string>> read_string_list_column(const std::string& name) const;

 private:
  explicit ParquetFile(std::shared_ptr<const ParquetBackend> backend);
  std::shared_ptr<const ParquetBackend> backend_;
};

}  // namespace trajcat::data
