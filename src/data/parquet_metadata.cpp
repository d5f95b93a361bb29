#include "data/parquet_metadata.h"

#include "data/parquet_thrift.h"
#include "trajcat/core/error.h"

namespace trajcat::data {

using thrift::CompactReader;

std::string codec_name(int32_t codec) {
  switch (codec) {
    case kCodecUncompressed:
      return "UNCOMPRESSED";
    case kCodecSnappy:
      return "SNAPPY";
    case kCodecGzip:
      return "GZIP";
    case kCodecLzo:
      return "LZO";
    case kCodecBrotli:
      return "BROTLI";
    case kCodecLz4:
      return "LZ4";
    case kCodecZstd:
      return "ZSTD";
    case kCodecLz4Raw:
      return "LZ4_RAW";
    default:
      return fmt::format("codec {}", codec);
  }
}

std::string encoding_name(int32_t encoding) {
  switch (encoding) {
    case kEncodingPlain:
      return "PLAIN";
    case kEncodingPlainDictionary:
      return "PLAIN_DICTIONARY";
    case kEncodingRle:
      return "RLE";
    case kEncodingBitPacked:
      return "BIT_PACKED";
    case kEncodingDeltaBinaryPacked:
      return "DELTA_BINARY_PACKED";
    case kEncodingDeltaLengthByteArray:
      return "DELTA_LENGTH_BYTE_ARRAY";
    case kEncodingDeltaByteArray:
      return "DELTA_BYTE_ARRAY";
    case kEncodingRleDictionary:
      return "RLE_DICTIONARY";
    case kEncodingByteStreamSplit:
      return "BYTE_STREAM_SPLIT";
    default:
      return fmt::format("encoding {}", encoding);
  }
}

namespace {

void require(CompactReader& in, bool present, const char* structure, const char* field) {
  if (!present)
    in.error(fmt::format("{} lacks a valid value for its required field '{}'", structure, field));
}

SchemaNode read_schema_element(CompactReader& in) {
  SchemaNode node;
  bool has_name = false;
  in.read_struct([&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        node.has_type = true;
        node.type = in.read_i32(t);
        break;
      case 2:
        node.type_length = in.read_i32(t);
        break;
      case 3:
        node.repetition = in.read_i32(t);
        break;
      case 4:
        node.name = in.read_binary(t);
        has_name = true;
        break;
      case 5:
        node.num_children = in.read_i32(t);
        break;
      case 6:
        node.converted_type = in.read_i32(t);
        break;
      case 10:  // LogicalType union: field 3 is LIST
        in.read_struct([&](int16_t lid, uint8_t lt) {
          if (lid == 3) node.logical_list = true;
          in.skip(lt);
        });
        break;
      default:
        in.skip(t);
    }
  });
  require(in, has_name, "SchemaElement", "name");
  return node;
}

ColumnChunkMeta read_column_chunk(CompactReader& in) {
  ColumnChunkMeta c;
  in.read_struct([&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        c.file_path = in.read_binary(t);
        break;
      case 3:
        c.has_meta_data = true;
        in.read_struct([&](int16_t mid, uint8_t mt) {
          switch (mid) {
            case 1:
              c.type = in.read_i32(mt);
              break;
            case 3:
              c.path_in_schema = in.read_string_list(mt);
              break;
            case 4:
              c.codec = in.read_i32(mt);
              break;
            case 5:
              c.num_values = in.read_i64(mt);
              break;
            case 6:
              c.total_uncompressed_size = in.read_i64(mt);
              break;
            case 7:
              c.total_compressed_size = in.read_i64(mt);
              break;
            case 9:
              c.data_page_offset = in.read_i64(mt);
              break;
            case 11:
              c.dictionary_page_offset = in.read_i64(mt);
              break;
            default:
              in.skip(mt);
          }
        });
        require(in, c.type >= 0, "ColumnMetaData", "type");
        require(in, c.codec >= 0, "ColumnMetaData", "codec");
        require(in, c.num_values >= 0, "ColumnMetaData", "num_values");
        require(in, c.total_compressed_size >= 0, "ColumnMetaData", "total_compressed_size");
        require(in, c.data_page_offset >= 0, "ColumnMetaData", "data_page_offset");
        break;
      default:
        in.skip(t);
    }
  });
  return c;
}

RowGroupMeta read_row_group(CompactReader& in) {
  RowGroupMeta rg;
  bool has_columns = false;
  in.read_struct([&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        has_columns = true;
        in.read_list(t, [&](uint8_t et) {
          if (et != thrift::kStruct) in.error("RowGroup.columns holds non-structs");
          rg.columns.push_back(read_column_chunk(in));
        });
        break;
      case 3:
        rg.num_rows = in.read_i64(t);
        break;
      default:
        in.skip(t);
    }
  });
  require(in, has_columns, "RowGroup", "columns");
  require(in, rg.num_rows >= 0, "RowGroup", "num_rows");
  return rg;
}

}  // namespace

FileMeta decode_file_metadata(const uint8_t* data, size_t size, const std::string& file) {
  CompactReader in(data, size, fmt::format("'{}': footer", file));
  FileMeta meta;
  bool has_schema = false, has_row_groups = false;
  in.read_struct([&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        meta.version = in.read_i32(t);
        break;
      case 2:
        has_schema = true;
        in.read_list(t, [&](uint8_t et) {
          if (et != thrift::kStruct) in.error("FileMetaData.schema holds non-structs");
          meta.schema.push_back(read_schema_element(in));
        });
        break;
      case 3:
        meta.num_rows = in.read_i64(t);
        break;
      case 4:
        has_row_groups = true;
        in.read_list(t, [&](uint8_t et) {
          if (et != thrift::kStruct) in.error("FileMetaData.row_groups holds non-structs");
          meta.row_groups.push_back(read_row_group(in));
        });
        break;
      case 6:
        meta.created_by = in.read_binary(t);
        break;
      default:
        in.skip(t);
    }
  });
  require(in, has_schema && !meta.schema.empty(), "FileMetaData", "schema");
  require(in, meta.num_rows >= 0, "FileMetaData", "num_rows");
  require(in, has_row_groups, "FileMetaData", "row_groups");
  return meta;
}

PageHeader decode_page_header(const uint8_t* data, size_t size, const std::string& what) {
  CompactReader in(data, size, what);
  PageHeader h;
  auto read_data_v1 = [&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        h.num_values = in.read_i32(t);
        break;
      case 2:
        h.encoding = in.read_i32(t);
        break;
      case 3:
        h.definition_level_encoding = in.read_i32(t);
        break;
      case 4:
        h.repetition_level_encoding = in.read_i32(t);
        break;
      default:
        in.skip(t);
    }
  };
  auto read_dictionary = [&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        h.num_values = in.read_i32(t);
        break;
      case 2:
        h.encoding = in.read_i32(t);
        break;
      default:
        in.skip(t);
    }
  };
  auto read_data_v2 = [&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        h.num_values = in.read_i32(t);
        break;
      case 2:
        h.num_nulls = in.read_i32(t);
        break;
      case 3:
        h.num_rows = in.read_i32(t);
        break;
      case 4:
        h.encoding = in.read_i32(t);
        break;
      case 5:
        h.definition_levels_byte_length = in.read_i32(t);
        break;
      case 6:
        h.repetition_levels_byte_length = in.read_i32(t);
        break;
      case 7:
        h.is_compressed = in.read_bool(t);
        break;
      default:
        in.skip(t);
    }
  };
  in.read_struct([&](int16_t id, uint8_t t) {
    switch (id) {
      case 1:
        h.type = in.read_i32(t);
        break;
      case 2:
        h.uncompressed_size = in.read_i32(t);
        break;
      case 3:
        h.compressed_size = in.read_i32(t);
        break;
      case 5:
        h.has_type_header = h.type == kPageData;
        if (h.has_type_header)
          in.read_struct(read_data_v1);
        else
          in.skip(t);
        break;
      case 7:
        h.has_type_header = h.type == kPageDictionary;
        if (h.has_type_header)
          in.read_struct(read_dictionary);
        else
          in.skip(t);
        break;
      case 8:
        h.has_type_header = h.type == kPageDataV2;
        if (h.has_type_header)
          in.read_struct(read_data_v2);
        else
          in.skip(t);
        break;
      default:
        in.skip(t);
    }
  });
  require(in, h.type >= 0, "PageHeader", "type");
  require(in, h.uncompressed_size >= 0, "PageHeader", "uncompressed_page_size");
  require(in, h.compressed_size >= 0, "PageHeader", "compressed_page_size");
  h.header_size = in.position();
  return h;
}

}  // namespace trajcat::data
