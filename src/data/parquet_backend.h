#pragma once
// Internal: the decoder interface behind trajcat::data::ParquetFile. A backend decodes the
// footer into ParquetColumns and one leaf column into levels + non-null values; the shared code
// in parquet_file.cpp assembles rows from those (null checks, list offsets, type conversion).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trajcat/data/parquet.h"

namespace trajcat::data {

/// Non-null values of one leaf column, widened: exactly one vector is used, chosen by the
/// physical type (BOOLEAN/INT32/INT64 → ints, FLOAT/DOUBLE → reals, byte arrays → bytes).
struct ParquetValues {
  std::vector<int64_t> ints;
  std::vector<double> reals;
  std::vector<std::string> bytes;

  size_t size() const { return ints.size() + reals.size() + bytes.size(); }
};

/// A leaf column of the whole file (all row groups concatenated).
struct DecodedColumn {
  int64_t num_entries = 0;          ///< level entries (rows for a flat column)
  std::vector<int16_t> definition;  ///< one per entry; empty when max_definition_level == 0
  std::vector<int16_t> repetition;  ///< one per entry; empty when max_repetition_level == 0
  ParquetValues values;             ///< one per entry whose definition level is the maximum
};

class ParquetBackend {
 public:
  virtual ~ParquetBackend() = default;
  virtual const std::string& path() const = 0;
  virtual int64_t num_rows() const = 0;
  virtual int64_t num_row_groups() const = 0;
  virtual const std::vector<ParquetColumn>& columns() const = 0;
  /// Decodes one leaf column; throws trajcat::Error naming the file and column.
  virtual DecodedColumn decode(const ParquetColumn& column) const = 0;
};

/// trajcat's own decoder over the file's bytes (parquet_native.cpp).
std::shared_ptr<const ParquetBackend> open_native_parquet(std::vector<uint8_t> bytes,
                                                          const std::string& name);
/// Arrow's parquet (parquet_arrow.cpp; only built with TRAJCAT_WITH_ARROW_PARQUET).
std::shared_ptr<const ParquetBackend> open_arrow_parquet(const std::string& path);

}  // namespace trajcat::data
