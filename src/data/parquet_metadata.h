#pragma once
// Internal: the parts of Parquet's footer (FileMetaData) and page headers the reader uses,
// decoded from the Thrift compact protocol (field ids from parquet-format's parquet.thrift).
// Unknown fields are skipped; required fields that are missing are errors.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "data/parquet_schema.h"

namespace trajcat::data {

/// parquet-format CompressionCodec values.
enum ParquetCodec : int32_t {
  kCodecUncompressed = 0,
  kCodecSnappy = 1,
  kCodecGzip = 2,
  kCodecLzo = 3,
  kCodecBrotli = 4,
  kCodecLz4 = 5,
  kCodecZstd = 6,
  kCodecLz4Raw = 7,
};

/// parquet-format Encoding values.
enum ParquetEncoding : int32_t {
  kEncodingPlain = 0,
  kEncodingPlainDictionary = 2,
  kEncodingRle = 3,
  kEncodingBitPacked = 4,
  kEncodingDeltaBinaryPacked = 5,
  kEncodingDeltaLengthByteArray = 6,
  kEncodingDeltaByteArray = 7,
  kEncodingRleDictionary = 8,
  kEncodingByteStreamSplit = 9,
};

/// parquet-format PageType values.
enum ParquetPageType : int32_t {
  kPageData = 0,
  kPageIndex = 1,
  kPageDictionary = 2,
  kPageDataV2 = 3,
};

std::string codec_name(int32_t codec);
std::string encoding_name(int32_t encoding);

struct ColumnChunkMeta {
  bool has_meta_data = false;
  std::string file_path;  ///< set when the chunk lives in another file (unsupported)
  int32_t type = -1;
  std::vector<std::string> path_in_schema;
  int32_t codec = -1;
  int64_t num_values = -1;
  int64_t total_uncompressed_size = -1;
  int64_t total_compressed_size = -1;
  int64_t data_page_offset = -1;
  int64_t dictionary_page_offset = -1;  ///< -1 when absent
};

struct RowGroupMeta {
  std::vector<ColumnChunkMeta> columns;
  int64_t num_rows = -1;
};

struct FileMeta {
  int32_t version = 0;
  std::vector<SchemaNode> schema;
  int64_t num_rows = -1;
  std::vector<RowGroupMeta> row_groups;
  std::string created_by;
};

/// Decodes the footer `data[0, size)` of the file `file`.
FileMeta decode_file_metadata(const uint8_t* data, size_t size, const std::string& file);

struct PageHeader {
  int32_t type = -1;
  int32_t uncompressed_size = -1;
  int32_t compressed_size = -1;
  size_t header_size = 0;  ///< bytes the Thrift header itself took
  // DataPageHeader, DictionaryPageHeader, DataPageHeaderV2 (whichever `type` says).
  bool has_type_header = false;
  int32_t num_values = -1;
  int32_t encoding = -1;
  int32_t definition_level_encoding = kEncodingRle;
  int32_t repetition_level_encoding = kEncodingRle;
  int32_t num_nulls = 0;
  int32_t num_rows = 0;
  int32_t definition_levels_byte_length = 0;
  int32_t repetition_levels_byte_length = 0;
  bool is_compressed = true;
};

/// Decodes a page header from `data[0, size)`; `what` names it in error messages.
PageHeader decode_page_header(const uint8_t* data, size_t size, const std::string& what);

}  // namespace trajcat::data
