// Arrow-backed ParquetBackend: used by ParquetFile when CMake finds Arrow's parquet
// (find_package(Parquet CONFIG), TRAJCAT_WITH_ARROW_PARQUET). Debian 12 ships no Arrow, so this
// file compiles to nothing there and trajcat's own decoder (parquet_native.cpp) is used.
// Arrow decodes pages into levels + values; parquet_file.cpp assembles rows as for the native
// decoder, so both give the same results and the same errors for nulls and ragged lists.

#ifdef TRAJCAT_WITH_ARROW_PARQUET

#include <parquet/api/reader.h>

#include <exception>
#include <memory>
#include <utility>

#include "data/parquet_backend.h"
#include "data/parquet_schema.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

void flatten_schema(const parquet::schema::Node& node, std::vector<SchemaNode>* out) {
  SchemaNode s;
  s.name = node.name();
  s.repetition = static_cast<int32_t>(node.repetition());
  s.logical_list = (node.logical_type() && node.logical_type()->is_list()) ||
                   node.converted_type() == parquet::ConvertedType::LIST;
  if (node.is_primitive()) {
    const auto& leaf = static_cast<const parquet::schema::PrimitiveNode&>(node);
    s.has_type = true;
    s.type = static_cast<int32_t>(leaf.physical_type());
    s.type_length = leaf.type_length();
    out->push_back(std::move(s));
    return;
  }
  const auto& group = static_cast<const parquet::schema::GroupNode&>(node);
  s.num_children = group.field_count();
  out->push_back(std::move(s));
  for (int i = 0; i < group.field_count(); ++i) flatten_schema(*group.field(i), out);
}

template <typename Reader, typename Store>
void read_chunk(parquet::ColumnReader& column, DecodedColumn* out, Store&& store) {
  auto& reader = static_cast<Reader&>(column);
  constexpr int64_t kBatch = 4096;
  std::vector<int16_t> def(kBatch), rep(kBatch);
  std::unique_ptr<typename Reader::T[]> values(new typename Reader::T[kBatch]);  // T may be bool
  while (reader.HasNext()) {
    int64_t values_read = 0;
    int64_t levels = reader.ReadBatch(kBatch, def.data(), rep.data(), values.get(), &values_read);
    if (reader.descr()->max_definition_level() > 0) {
      out->definition.insert(out->definition.end(), def.begin(), def.begin() + levels);
    }
    if (reader.descr()->max_repetition_level() > 0) {
      out->repetition.insert(out->repetition.end(), rep.begin(), rep.begin() + levels);
    }
    out->num_entries += levels;
    for (int64_t i = 0; i < values_read; ++i) store(values[i]);
  }
}

class ArrowParquet : public ParquetBackend {
 public:
  explicit ArrowParquet(const std::string& path) : path_(path) {
    try {
      reader_ = parquet::ParquetFileReader::OpenFile(path, /*memory_map=*/false);
      std::vector<SchemaNode> schema;
      flatten_schema(*reader_->metadata()->schema()->group_node(), &schema);
      columns_ = build_columns(schema, path_);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      fail("'{}': {}", path_, e.what());
    }
  }

  const std::string& path() const override { return path_; }
  int64_t num_rows() const override { return reader_->metadata()->num_rows(); }
  int64_t num_row_groups() const override { return reader_->metadata()->num_row_groups(); }
  const std::vector<ParquetColumn>& columns() const override { return columns_; }

  DecodedColumn decode(const ParquetColumn& c) const override {
    DecodedColumn out;
    try {
      for (int g = 0; g < reader_->metadata()->num_row_groups(); ++g) {
        std::shared_ptr<parquet::RowGroupReader> row_group = reader_->RowGroup(g);
        std::shared_ptr<parquet::ColumnReader> col = row_group->Column(c.index);
        switch (c.type) {
          case ParquetType::kBoolean:
            read_chunk<parquet::BoolReader>(*col, &out,
                                            [&](bool v) { out.values.ints.push_back(v); });
            break;
          case ParquetType::kInt32:
            read_chunk<parquet::Int32Reader>(*col, &out,
                                             [&](int32_t v) { out.values.ints.push_back(v); });
            break;
          case ParquetType::kInt64:
            read_chunk<parquet::Int64Reader>(*col, &out,
                                             [&](int64_t v) { out.values.ints.push_back(v); });
            break;
          case ParquetType::kFloat:
            read_chunk<parquet::FloatReader>(*col, &out,
                                             [&](float v) { out.values.reals.push_back(v); });
            break;
          case ParquetType::kDouble:
            read_chunk<parquet::DoubleReader>(*col, &out,
                                              [&](double v) { out.values.reals.push_back(v); });
            break;
          case ParquetType::kByteArray:
            read_chunk<parquet::ByteArrayReader>(*col, &out, [&](const parquet::ByteArray& v) {
              out.values.bytes.emplace_back(reinterpret_cast<const char*>(v.ptr), v.len);
            });
            break;
          case ParquetType::kFixedLenByteArray:
            read_chunk<parquet::FixedLenByteArrayReader>(
                *col, &out, [&](const parquet::FixedLenByteArray& v) {
                  out.values.bytes.emplace_back(reinterpret_cast<const char*>(v.ptr),
                                                static_cast<size_t>(c.type_length));
                });
            break;
          default:
            fail("physical type {} is not supported", to_string(c.type));
        }
      }
    } catch (const std::exception& e) {
      fail("'{}': column '{}': {}", path_, c.name, e.what());
    }
    return out;
  }

 private:
  std::string path_;
  std::unique_ptr<parquet::ParquetFileReader> reader_;
  std::vector<ParquetColumn> columns_;
};

}  // namespace

std::shared_ptr<const ParquetBackend> open_arrow_parquet(const std::string& path) {
  return std::make_shared<ArrowParquet>(path);
}

}  // namespace trajcat::data

#endif  // TRAJCAT_WITH_ARROW_PARQUET
