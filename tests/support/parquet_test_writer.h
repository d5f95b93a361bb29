#pragma once
/// A small Parquet *writer* for tests only: builds files that exercise the reader's encodings,
/// codecs, page versions and column shapes (and lets a test plant unsupported codec / encoding
/// ids). Not a general writer: no statistics, no page index, one leaf per top-level field.

#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::testing {

/// Column shapes: a required or optional leaf, or a 3-level LIST group
/// (optional group <name> (LIST) { repeated group list { optional <type> element } }).
enum class TestShape { kRequired, kOptional, kList };

struct TestColumn {
  std::string name;
  int type = 2;  ///< parquet physical type id (0 BOOLEAN ... 7 FIXED_LEN_BYTE_ARRAY)
  TestShape shape = TestShape::kRequired;
  int type_length = 0;                ///< FIXED_LEN_BYTE_ARRAY (INT96 uses 12)
  bool dictionary = false;            ///< dictionary page + dictionary-encoded data pages
  std::vector<int64_t> ints;          ///< non-null values of BOOLEAN / INT32 / INT64
  std::vector<double> reals;          ///< non-null values of FLOAT / DOUBLE
  std::vector<std::string> bytes;     ///< non-null values of byte-array types (and INT96)
  std::vector<bool> nulls;            ///< kOptional: per row, true = null (empty = no nulls)
  std::vector<int64_t> list_lengths;  ///< kList: elements per row, -1 = null row
  int32_t encoding_override = -1;     ///< written in data page headers instead of the real one
};

struct TestWriteOptions {
  int32_t codec = 0;            ///< 0 UNCOMPRESSED, 1 SNAPPY, 2 GZIP, 6 ZSTD
  int32_t codec_override = -1;  ///< codec id written in ColumnMetaData instead of `codec`
  bool data_page_v2 = false;
  int64_t rows_per_page = 0;       ///< 0: one data page per column chunk
  int64_t rows_per_row_group = 0;  ///< 0: one row group
  /// >= 0: written as the file's and row groups' num_rows and the chunks' num_values instead of
  /// the real counts (for tests of absurd claimed sizes)
  int64_t claimed_rows = -1;
};

/// Encodes a whole file with `num_rows` rows.
std::vector<uint8_t> write_test_parquet(const std::vector<TestColumn>& columns, int64_t num_rows,
                                        const TestWriteOptions& options = {});
/// Same, written to `path` (parent directories are created).
void write_test_parquet_file(const std::string& path, const std::vector<TestColumn>& columns,
                             int64_t num_rows, const TestWriteOptions& options = {});

// Column builders.
TestColumn int64_column(const std::string& name, std::vector<int64_t> values,
                        bool dictionary = false);
TestColumn double_column(const std::string& name, std::vector<double> values,
                         bool dictionary = false);
TestColumn float_column(const std::string& name, std::vector<double> values,
                        bool dictionary = false);
TestColumn string_column(const std::string& name, std::vector<std::string> values,
                         bool dictionary = false);
/// list<float> with `width` elements per row; values row-major.
TestColumn float_list_column(const std::string& name, std::vector<double> values, int64_t width,
                             bool dictionary = false);
TestColumn string_list_column(const std::string& name,
                              const std::vector<std::vector<std::string>>& rows,
                              bool dictionary = false);

}  // namespace trajcat::testing
