// trajcat's own Parquet decoder: footer validation and per-column decoding over the file's
// bytes held in memory.

#include <cstring>
#include <utility>

#include "data/parquet_backend.h"
#include "data/parquet_chunk.h"
#include "data/parquet_metadata.h"
#include "data/parquet_schema.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

constexpr size_t kMagicSize = 4;
constexpr size_t kTailSize = 8;  // footer length (4) + "PAR1"

class NativeParquet : public ParquetBackend {
 public:
  NativeParquet(std::vector<uint8_t> bytes, std::string name)
      : bytes_(std::move(bytes)), path_(std::move(name)) {
    const size_t size = bytes_.size();
    if (size < kMagicSize + kTailSize) {
      fail("'{}': not a parquet file: {} bytes is too short", path_, size);
    }
    if (std::memcmp(bytes_.data(), "PAR1", 4) != 0) {
      fail("'{}': not a parquet file: it does not start with 'PAR1'", path_);
    }
    if (std::memcmp(bytes_.data() + size - 4, "PAR1", 4) != 0) {
      fail("'{}': not a parquet file or truncated: it does not end with 'PAR1'", path_);
    }
    uint32_t footer_size;
    std::memcpy(&footer_size, bytes_.data() + size - kTailSize, 4);
    if (footer_size == 0 || footer_size > size - kMagicSize - kTailSize) {
      fail("'{}': footer length {} does not fit the file's {} bytes", path_, footer_size, size);
    }
    data_end_ = size - kTailSize - footer_size;
    meta_ = decode_file_metadata(bytes_.data() + data_end_, footer_size, path_);
    columns_ = build_columns(meta_.schema, path_);
    int64_t rows = 0;
    for (size_t g = 0; g < meta_.row_groups.size(); ++g) {
      const RowGroupMeta& rg = meta_.row_groups[g];
      if (rg.columns.size() != columns_.size()) {
        fail("'{}': row group {} has {} column chunks, the schema has {} leaf columns", path_, g,
             rg.columns.size(), columns_.size());
      }
      if (rg.num_rows > meta_.num_rows - rows) {
        fail("'{}': row groups hold more rows than the footer's num_rows = {}", path_,
             meta_.num_rows);
      }
      rows += rg.num_rows;
    }
    if (rows != meta_.num_rows) {
      fail("'{}': row groups hold {} rows, the footer says num_rows = {}", path_, rows,
           meta_.num_rows);
    }
  }

  const std::string& path() const override { return path_; }
  int64_t num_rows() const override { return meta_.num_rows; }
  int64_t num_row_groups() const override { return static_cast<int64_t>(meta_.row_groups.size()); }
  const std::vector<ParquetColumn>& columns() const override { return columns_; }

  DecodedColumn decode(const ParquetColumn& column) const override {
    switch (column.type) {
      case ParquetType::kBoolean:
      case ParquetType::kInt32:
      case ParquetType::kInt64:
      case ParquetType::kFloat:
      case ParquetType::kDouble:
      case ParquetType::kByteArray:
      case ParquetType::kFixedLenByteArray:
        break;
      default:
        fail("'{}': column '{}': physical type {} is not supported", path_, column.name,
             to_string(column.type));
    }
    DecodedColumn out;
    for (const RowGroupMeta& rg : meta_.row_groups) {
      decode_column_chunk(bytes_.data(), data_end_, rg.columns[static_cast<size_t>(column.index)],
                          column, rg.num_rows, path_, &out);
    }
    return out;
  }

 private:
  std::vector<uint8_t> bytes_;
  std::string path_;
  size_t data_end_ = 0;
  FileMeta meta_;
  std::vector<ParquetColumn> columns_;
};

}  // namespace

std::shared_ptr<const ParquetBackend> open_native_parquet(std::vector<uint8_t> bytes,
                                                          const std::string& name) {
  return std::make_shared<NativeParquet>(std::move(bytes), name);
}

}  // namespace trajcat::data
