#pragma once
// Internal: turning Parquet's flattened schema tree into leaf columns with their levels and
// lookup names (see ParquetColumn in trajcat/data/parquet.h).

#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/data/parquet.h"

namespace trajcat::data {

/// One SchemaElement of the footer's depth-first schema list (element 0 is the root).
struct SchemaNode {
  std::string name;
  bool has_type = false;  ///< leaves carry a physical type, groups do not
  int32_t type = 0;
  int32_t type_length = 0;
  int32_t repetition = 0;  ///< 0 required, 1 optional, 2 repeated
  int32_t num_children = 0;
  int32_t converted_type = -1;
  bool logical_list = false;  ///< LogicalType LIST
};

/// Leaf columns of `schema`, in order. Throws trajcat::Error naming `file` when the tree is
/// malformed (children past the end, a group without children, a bad repetition value).
std::vector<ParquetColumn> build_columns(const std::vector<SchemaNode>& schema,
                                         const std::string& file);

}  // namespace trajcat::data
