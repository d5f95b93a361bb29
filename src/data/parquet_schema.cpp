#include "data/parquet_schema.h"

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

constexpr int32_t kConvertedList = 3;
constexpr int kMaxSchemaDepth = 64;

bool is_list_group(const SchemaNode& node) {
  return !node.has_type && (node.logical_list || node.converted_type == kConvertedList);
}

std::string join(const std::vector<const SchemaNode*>& nodes, size_t begin, size_t end) {
  std::string out;
  for (size_t i = begin; i < end; ++i) {
    if (!out.empty()) out += '.';
    out += nodes[i]->name;
  }
  return out;
}

class Builder {
 public:
  Builder(const std::vector<SchemaNode>& schema, const std::string& file)
      : schema_(schema), file_(file) {}

  std::vector<ParquetColumn> build() {
    const SchemaNode& root = schema_[0];
    if (root.has_type || root.num_children < 0) fail("'{}': schema root is not a group", file_);
    next_ = 1;
    for (int32_t i = 0; i < root.num_children; ++i) visit(1);
    if (next_ != schema_.size()) {
      fail("'{}': schema lists {} elements but its tree covers {}", file_, schema_.size(), next_);
    }
    return std::move(columns_);
  }

 private:
  void visit(int depth) {
    if (depth > kMaxSchemaDepth) fail("'{}': schema nested deeper than {}", file_, kMaxSchemaDepth);
    if (next_ >= schema_.size()) {
      fail("'{}': schema tree claims more elements than the {} listed", file_, schema_.size());
    }
    const SchemaNode& node = schema_[next_++];
    if (node.repetition < 0 || node.repetition > 2) {
      fail("'{}': schema element '{}' has repetition {}, expected 0..2", file_, node.name,
           node.repetition);
    }
    path_.push_back(&node);
    if (node.has_type) {
      add_leaf();
    } else {
      if (node.num_children <= 0) {
        fail("'{}': schema group '{}' has {} children", file_, node.name, node.num_children);
      }
      for (int32_t i = 0; i < node.num_children; ++i) visit(depth + 1);
    }
    path_.pop_back();
  }

  void add_leaf() {
    const SchemaNode& leaf = *path_.back();
    ParquetColumn c;
    c.path = join(path_, 0, path_.size());
    c.name = c.path;
    c.type = static_cast<ParquetType>(leaf.type);
    c.type_length = leaf.type_length;
    c.index = static_cast<int>(columns_.size());
    size_t repeated_at = path_.size();
    for (size_t i = 0; i < path_.size(); ++i) {
      int32_t rep = path_[i]->repetition;
      if (rep == 2 && c.max_repetition_level == 0) {
        repeated_at = i;
        c.list_definition_level = c.max_definition_level;
      }
      if (rep != 0) ++c.max_definition_level;
      if (rep == 2) ++c.max_repetition_level;
    }
    if (c.max_repetition_level == 1) {
      c.is_list = true;
      bool listed_parent = repeated_at > 0 && is_list_group(*path_[repeated_at - 1]);
      bool element_leaf = repeated_at + 2 == path_.size() || repeated_at + 1 == path_.size();
      if (listed_parent && element_leaf) {
        c.name = join(path_, 0, repeated_at);  // 3-level LIST, or 2-level with a LIST parent
      } else if (repeated_at + 1 == path_.size()) {
        c.name = c.path;  // a bare repeated leaf
      }
    } else if (c.max_repetition_level > 1) {
      c.unsupported = fmt::format("nested lists (repetition level {}) are not supported",
                                  c.max_repetition_level);
    }
    columns_.push_back(std::move(c));
  }

  const std::vector<SchemaNode>& schema_;
  const std::string& file_;
  size_t next_ = 0;
  std::vector<const SchemaNode*> path_;
  std::vector<ParquetColumn> columns_;
};

}  // namespace

std::vector<ParquetColumn> build_columns(const std::vector<SchemaNode>& schema,
                                         const std::string& file) {
  if (schema.empty()) fail("'{}': empty schema", file);
  return Builder(schema, file).build();
}

}  // namespace trajcat::data
