#include "data/parquet_chunk.h"

#include <algorithm>
#include <cstring>

#include "data/parquet_codec.h"
#include "data/parquet_encoding.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

// Decoded sizes are capped by what the encoded bytes could plausibly hold: a floor for small
// chunks plus a fixed expansion ratio (RLE runs and compressors can expand a lot, but not
// without bound), so a corrupt size cannot make the reader allocate gigabytes.
constexpr uint64_t kExpansionFloor = uint64_t{1} << 22;
constexpr uint64_t kExpansionRatio = 1024;

uint64_t expansion_cap(uint64_t encoded_bytes) {
  return kExpansionFloor + kExpansionRatio * encoded_bytes;
}

/// Room for `claimed` more entries in `v`, trusted only up to what plainly encoded data of
/// `encoded_bytes` could hold (a larger claim still decodes, growing as it goes): one
/// allocation per column instead of a doubling series, whose copies and fresh pages were a
/// quarter of the page faults of loading the G1 set.
template <typename T>
void reserve_more(std::vector<T>& v, int64_t claimed, int64_t encoded_bytes) {
  const int64_t trusted = std::min<int64_t>(claimed, 16 * encoded_bytes + 4096);
  if (trusted > 0) v.reserve(v.size() + static_cast<size_t>(trusted));
}

uint32_t load_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

void append_from_dictionary(const ParquetValues& dict, const std::vector<uint32_t>& indices,
                            ParquetValues* out) {
  size_t n = dict.size();
  for (uint32_t i : indices) {
    if (i >= n) fail("dictionary index {} is out of range (dictionary holds {} values)", i, n);
  }
  if (!dict.ints.empty()) {
    for (uint32_t i : indices) out->ints.push_back(dict.ints[i]);
  } else if (!dict.reals.empty()) {
    for (uint32_t i : indices) out->reals.push_back(dict.reals[i]);
  } else {
    for (uint32_t i : indices) out->bytes.push_back(dict.bytes[i]);
  }
}

class ChunkDecoder {
 public:
  ChunkDecoder(const ColumnChunkMeta& meta, const ParquetColumn& column, DecodedColumn* out)
      : meta_(meta), column_(column), out_(out) {}

  void run(const uint8_t* file, size_t data_end, int64_t row_group_rows) {
    check_meta();
    int64_t start = meta_.data_page_offset;
    if (meta_.dictionary_page_offset > 0 && meta_.dictionary_page_offset < start) {
      start = meta_.dictionary_page_offset;
    }
    if (start < 4 || static_cast<uint64_t>(start) > data_end ||
        static_cast<uint64_t>(meta_.total_compressed_size) >
            data_end - static_cast<size_t>(start)) {
      fail("column chunk [{}, +{}) lies outside the file's data [4, {})", start,
           meta_.total_compressed_size, data_end);
    }
    if (static_cast<uint64_t>(meta_.num_values) >
        expansion_cap(static_cast<uint64_t>(meta_.total_compressed_size))) {
      fail("column chunk claims {} values in {} bytes", meta_.num_values,
           meta_.total_compressed_size);
    }
    reserve_output();
    size_t pos = static_cast<size_t>(start);
    const size_t end = pos + static_cast<size_t>(meta_.total_compressed_size);
    while (chunk_entries_ < meta_.num_values) {
      if (pos >= end) {
        fail("column chunk ends after {} of its {} values", chunk_entries_, meta_.num_values);
      }
      page_offset_ = pos;
      PageHeader h =
          decode_page_header(file + pos, end - pos, fmt::format("page header at byte {}", pos));
      pos += h.header_size;
      if (static_cast<uint64_t>(h.uncompressed_size) >
          expansion_cap(static_cast<uint64_t>(h.compressed_size))) {
        page_fail("claims {} uncompressed bytes from {}", h.uncompressed_size, h.compressed_size);
      }
      if (static_cast<size_t>(h.compressed_size) > end - pos) {
        page_fail("compressed size {} runs past the column chunk ({} bytes left)",
                  h.compressed_size, end - pos);
      }
      const uint8_t* body = file + pos;
      pos += static_cast<size_t>(h.compressed_size);
      if (h.type == kPageIndex) continue;
      if (!h.has_type_header) page_fail("page of type {} lacks its type-specific header", h.type);
      switch (h.type) {
        case kPageDictionary:
          read_dictionary(h, body);
          break;
        case kPageData:
          read_data_v1(h, body);
          break;
        case kPageDataV2:
          read_data_v2(h, body);
          break;
        default:
          page_fail("unsupported page type {}", h.type);
      }
    }
    if (chunk_rows_ != row_group_rows) {
      fail("column chunk holds {} rows, its row group has {}", chunk_rows_, row_group_rows);
    }
  }

 private:
  template <typename... Args>
  [[noreturn]] void page_fail(fmt::format_string<Args...> format, Args&&... args) const {
    fail("page at byte {}: {}", page_offset_, fmt::format(format, std::forward<Args>(args)...));
  }

  void check_meta() const {
    if (!meta_.has_meta_data) fail("column chunk has no ColumnMetaData");
    if (!meta_.file_path.empty()) {
      fail("column chunk stored in another file ('{}') is not supported", meta_.file_path);
    }
    if (meta_.type != static_cast<int32_t>(column_.type)) {
      fail("column chunk has type {}, the schema says {}",
           to_string(static_cast<ParquetType>(meta_.type)), to_string(column_.type));
    }
    std::string path;
    for (const auto& part : meta_.path_in_schema) path += (path.empty() ? "" : ".") + part;
    if (path != column_.path) fail("column chunk is for '{}', expected '{}'", path, column_.path);
    if (!codec_supported(meta_.codec)) {
      fail("compression codec {} is not supported (supported: UNCOMPRESSED, SNAPPY, GZIP, ZSTD)",
           codec_name(meta_.codec));
    }
  }

  std::vector<uint8_t> page_bytes(const uint8_t* data, size_t size, size_t expected,
                                  bool compressed) const {
    if (!compressed || meta_.codec == kCodecUncompressed) {
      if (size != expected) page_fail("holds {} bytes, its header says {}", size, expected);
      return std::vector<uint8_t>(data, data + size);
    }
    if (size == 0 && expected == 0) return {};
    try {
      return decompress(meta_.codec, data, size, expected);
    } catch (const Error& e) {
      page_fail("{}", e.what());
    }
  }

  void read_dictionary(const PageHeader& h, const uint8_t* body) {
    if (has_dictionary_) page_fail("second dictionary page in one column chunk");
    if (chunk_entries_ > 0) page_fail("dictionary page after data pages");
    if (h.encoding != kEncodingPlain && h.encoding != kEncodingPlainDictionary) {
      page_fail("dictionary page encoding {} is not supported", encoding_name(h.encoding));
    }
    if (h.num_values < 0) page_fail("dictionary page has {} values", h.num_values);
    std::vector<uint8_t> data = page_bytes(body, static_cast<size_t>(h.compressed_size),
                                           static_cast<size_t>(h.uncompressed_size), true);
    try {
      decode_plain(data.data(), data.size(), column_.type, column_.type_length, h.num_values,
                   &dictionary_);
    } catch (const Error& e) {
      page_fail("dictionary: {}", e.what());
    }
    has_dictionary_ = true;
  }

  void begin_page(int32_t num_values) {
    if (num_values < 0) page_fail("has {} values", num_values);
    if (num_values > meta_.num_values - chunk_entries_) {
      page_fail("holds {} values but only {} of the column chunk's {} remain", num_values,
                meta_.num_values - chunk_entries_, meta_.num_values);
    }
  }

  void read_data_v1(const PageHeader& h, const uint8_t* body) {
    begin_page(h.num_values);
    std::vector<uint8_t> data = page_bytes(body, static_cast<size_t>(h.compressed_size),
                                           static_cast<size_t>(h.uncompressed_size), true);
    size_t pos = 0;
    auto level_section = [&](int32_t encoding, const char* kind) {
      if (encoding != kEncodingRle) {
        page_fail("{} level encoding {} is not supported", kind, encoding_name(encoding));
      }
      if (data.size() - pos < 4) page_fail("{} levels run past the page", kind);
      uint32_t length = load_u32(data.data() + pos);
      pos += 4;
      if (length > data.size() - pos) page_fail("{} levels run past the page", kind);
      pos += length;
      return std::make_pair(data.data() + pos - length, static_cast<size_t>(length));
    };
    std::pair<const uint8_t*, size_t> rep{nullptr, 0}, def{nullptr, 0};
    if (column_.max_repetition_level > 0) {
      rep = level_section(h.repetition_level_encoding, "repetition");
    }
    if (column_.max_definition_level > 0) {
      def = level_section(h.definition_level_encoding, "definition");
    }
    decode_page(h.num_values, rep, def, data.data() + pos, data.size() - pos, h.encoding);
  }

  void read_data_v2(const PageHeader& h, const uint8_t* body) {
    begin_page(h.num_values);
    const int64_t rep_len = h.repetition_levels_byte_length;
    const int64_t def_len = h.definition_levels_byte_length;
    if (rep_len < 0 || def_len < 0 || rep_len + def_len > h.compressed_size ||
        rep_len + def_len > h.uncompressed_size) {
      page_fail("level lengths {} + {} exceed the page ({} / {} bytes)", rep_len, def_len,
                h.compressed_size, h.uncompressed_size);
    }
    std::pair<const uint8_t*, size_t> rep{body, static_cast<size_t>(rep_len)};
    std::pair<const uint8_t*, size_t> def{body + rep_len, static_cast<size_t>(def_len)};
    const size_t levels = static_cast<size_t>(rep_len + def_len);
    std::vector<uint8_t> values =
        page_bytes(body + levels, static_cast<size_t>(h.compressed_size) - levels,
                   static_cast<size_t>(h.uncompressed_size) - levels, h.is_compressed);
    // num_nulls and num_rows are not checked: writers have got them wrong (Arrow < 12 wrote bad
    // num_rows, parquet-java < 1.18 num_nulls = -1); the levels decide, checked per chunk.
    decode_page(h.num_values, rep, def, values.data(), values.size(), h.encoding);
  }

  void reserve_output() {
    const int64_t n = meta_.num_values;
    const int64_t bytes = meta_.total_compressed_size;
    if (column_.max_repetition_level > 0) reserve_more(out_->repetition, n, bytes);
    if (column_.max_definition_level > 0) reserve_more(out_->definition, n, bytes);
    switch (column_.type) {
      case ParquetType::kBoolean:
      case ParquetType::kInt32:
      case ParquetType::kInt64:
        reserve_more(out_->values.ints, n, bytes);
        break;
      case ParquetType::kFloat:
      case ParquetType::kDouble:
        reserve_more(out_->values.reals, n, bytes);
        break;
      default:
        break;  // byte arrays: strings, sized as they come
    }
  }

  void decode_levels(std::pair<const uint8_t*, size_t> section, int max_level, int32_t count,
                     const char* kind, std::vector<int16_t>* out) {
    scratch_.clear();
    try {
      decode_rle_hybrid(section.first, section.second, bit_width_for(max_level), count, &scratch_);
    } catch (const Error& e) {
      page_fail("{} levels: {}", kind, e.what());
    }
    for (uint32_t level : scratch_) {
      if (level > static_cast<uint32_t>(max_level)) {
        page_fail("{} level {} exceeds the column's maximum {}", kind, level, max_level);
      }
      out->push_back(static_cast<int16_t>(level));
    }
  }

  // Decodes levels and values of one data page.
  void decode_page(int32_t num_values, std::pair<const uint8_t*, size_t> rep,
                   std::pair<const uint8_t*, size_t> def, const uint8_t* values, size_t values_size,
                   int32_t encoding) {
    if (column_.max_repetition_level > 0) {
      size_t first = out_->repetition.size();
      decode_levels(rep, column_.max_repetition_level, num_values, "repetition", &out_->repetition);
      if (num_values > 0 && chunk_entries_ == 0 && out_->repetition[first] != 0) {
        page_fail("the first value continues a row that never started");
      }
      for (size_t i = first; i < out_->repetition.size(); ++i)
        chunk_rows_ += out_->repetition[i] == 0;
    } else {
      chunk_rows_ += num_values;
    }
    int64_t non_null = num_values;
    if (column_.max_definition_level > 0) {
      size_t first = out_->definition.size();
      decode_levels(def, column_.max_definition_level, num_values, "definition", &out_->definition);
      non_null = 0;
      for (size_t i = first; i < out_->definition.size(); ++i) {
        non_null += out_->definition[i] == column_.max_definition_level;
      }
    }
    try {
      decode_values(values, values_size, encoding, non_null);
    } catch (const Error& e) {
      page_fail("{} values: {}", encoding_name(encoding), e.what());
    }
    out_->num_entries += num_values;
    chunk_entries_ += num_values;
  }

  void decode_values(const uint8_t* data, size_t size, int32_t encoding, int64_t count) {
    switch (encoding) {
      case kEncodingPlain:
        decode_plain(data, size, column_.type, column_.type_length, count, &out_->values);
        return;
      case kEncodingPlainDictionary:
      case kEncodingRleDictionary: {
        if (!has_dictionary_) fail("dictionary-encoded page without a dictionary page");
        if (count == 0) return;
        if (size < 1) fail("missing the index bit width");
        scratch_.clear();
        decode_rle_hybrid(data + 1, size - 1, data[0], count, &scratch_);
        append_from_dictionary(dictionary_, scratch_, &out_->values);
        return;
      }
      case kEncodingRle: {
        if (column_.type != ParquetType::kBoolean) fail("RLE is only supported for BOOLEAN");
        if (size < 4 || load_u32(data) > size - 4) fail("RLE length prefix runs past the page");
        scratch_.clear();
        decode_rle_hybrid(data + 4, load_u32(data), 1, count, &scratch_);
        for (uint32_t v : scratch_) out_->values.ints.push_back(v);
        return;
      }
      default:
        fail("encoding is not supported (supported: PLAIN, dictionary, RLE booleans)");
    }
  }

  const ColumnChunkMeta& meta_;
  const ParquetColumn& column_;
  DecodedColumn* out_;
  ParquetValues dictionary_;
  bool has_dictionary_ = false;
  int64_t chunk_entries_ = 0;
  int64_t chunk_rows_ = 0;
  size_t page_offset_ = 0;
  std::vector<uint32_t> scratch_;
};

}  // namespace

void decode_column_chunk(const uint8_t* file, size_t data_end, const ColumnChunkMeta& meta,
                         const ParquetColumn& column, int64_t row_group_rows,
                         const std::string& file_name, DecodedColumn* out) {
  try {
    ChunkDecoder(meta, column, out).run(file, data_end, row_group_rows);
  } catch (const Error& e) {
    fail("'{}': column '{}': {}", file_name, column.name, e.what());
  }
}

}  // namespace trajcat::data
