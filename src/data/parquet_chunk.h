#pragma once
// Internal: decoding one column chunk (dictionary page + data pages v1/v2) of a row group.

#include <cstddef>
#include <cstdint>
#include <string>

#include "data/parquet_backend.h"
#include "data/parquet_metadata.h"

namespace trajcat::data {

/// Decodes the chunk `meta` of leaf `column` from file[0, data_end) (data_end: where the
/// footer starts) and appends its levels and values to `out`. `row_group_rows` is the row
/// group's num_rows, checked against the decoded rows. Throws trajcat::Error naming `file`,
/// the column and the page on corrupt data or an unsupported encoding / codec.
void decode_column_chunk(const uint8_t* file, size_t data_end, const ColumnChunkMeta& meta,
                         const ParquetColumn& column, int64_t row_group_rows,
                         const std::string& file_name, DecodedColumn* out);

}  // namespace trajcat::data
