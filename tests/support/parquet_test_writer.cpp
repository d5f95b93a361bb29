#include "support/parquet_test_writer.h"

#include <snappy-c.h>
#include <zlib.h>
#include <zstd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

namespace trajcat::testing {
namespace {

enum : int { kBoolean = 0, kInt32 = 1, kInt64 = 2, kInt96 = 3, kFloat = 4, kDouble = 5 };
enum : uint8_t { kI32 = 5, kI64 = 6, kBinary = 8, kList = 9, kStruct = 12 };

// Thrift compact protocol encoder (the subset the footer and page headers need).
class Thrift {
 public:
  Thrift() { last_.push_back(0); }
  void i32(int16_t id, int64_t v) {
    header(id, kI32);
    zigzag(v);
  }
  void i64(int16_t id, int64_t v) {
    header(id, kI64);
    zigzag(v);
  }
  void binary(int16_t id, const std::string& s) {
    header(id, kBinary);
    raw_binary(s);
  }
  void boolean(int16_t id, bool v) { header(id, v ? 1 : 2); }
  void begin_struct(int16_t id) {
    header(id, kStruct);
    last_.push_back(0);
  }
  void end_struct() {
    out_.push_back(0);
    last_.pop_back();
  }
  void begin_list(int16_t id, uint8_t element_type, size_t size) {
    header(id, kList);
    if (size < 15) {
      out_.push_back(static_cast<char>((size << 4) | element_type));
    } else {
      out_.push_back(static_cast<char>(0xf0 | element_type));
      varint(size);
    }
  }
  void list_i32(int64_t v) { zigzag(v); }
  void list_binary(const std::string& s) { raw_binary(s); }
  void begin_list_struct() { last_.push_back(0); }
  std::string finish() {
    out_.push_back(0);  // STOP of the top-level struct
    return out_;
  }

 private:
  void header(int16_t id, uint8_t type) {
    int delta = id - last_.back();
    if (delta > 0 && delta <= 15) {
      out_.push_back(static_cast<char>((delta << 4) | type));
    } else {
      out_.push_back(static_cast<char>(type));
      zigzag(id);
    }
    last_.back() = id;
  }
  void varint(uint64_t v) {
    while (v >= 0x80) {
      out_.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    out_.push_back(static_cast<char>(v));
  }
  void zigzag(int64_t v) {
    varint((static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63));
  }
  void raw_binary(const std::string& s) {
    varint(s.size());
    out_ += s;
  }
  std::string out_;
  std::vector<int16_t> last_;
};

void put_u32(std::string* out, uint32_t v) { out->append(reinterpret_cast<const char*>(&v), 4); }

int bit_width(uint64_t max_value) {
  int w = 0;
  while (max_value > 0) {
    ++w;
    max_value >>= 1;
  }
  return w;
}

void put_uleb(std::string* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

// RLE / bit-packed hybrid: runs of >= 8 equal values as RLE runs, the rest bit-packed in groups
// of 8 (only the final group is padded), so both run kinds are exercised.
std::string rle_hybrid(const std::vector<uint32_t>& v, int width) {
  std::string out;
  const size_t value_bytes = static_cast<size_t>((width + 7) / 8);
  auto equal_run = [&](size_t i) {
    size_t j = i;
    while (j < v.size() && v[j] == v[i]) ++j;
    return j - i;
  };
  size_t i = 0;
  while (i < v.size()) {
    size_t run = equal_run(i);
    if (run >= 8) {
      put_uleb(&out, run << 1);
      for (size_t b = 0; b < value_bytes; ++b) out.push_back(static_cast<char>(v[i] >> (8 * b)));
      i += run;
      continue;
    }
    size_t j = i;
    while (j < v.size() && equal_run(j) < 8) j += 8;
    if (j > v.size()) j = v.size();
    size_t groups = (j - i + 7) / 8;
    put_uleb(&out, (groups << 1) | 1);
    std::string packed(groups * static_cast<size_t>(width), '\0');
    for (size_t k = 0; k < groups * 8; ++k) {
      uint64_t value = i + k < j ? v[i + k] : 0;
      for (int bit = 0; bit < width; ++bit) {
        if ((value >> bit) & 1) {
          size_t pos = k * static_cast<size_t>(width) + static_cast<size_t>(bit);
          packed[pos / 8] = static_cast<char>(packed[pos / 8] | (1 << (pos % 8)));
        }
      }
    }
    out += packed;
    i = j;
  }
  return out;
}

std::string plain_value(const TestColumn& c, size_t i) {
  std::string out;
  auto put = [&](const auto& v) { out.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
  switch (c.type) {
    case kInt32:
      put(static_cast<int32_t>(c.ints[i]));
      break;
    case kInt64:
      put(c.ints[i]);
      break;
    case kFloat:
      put(static_cast<float>(c.reals[i]));
      break;
    case kDouble:
      put(c.reals[i]);
      break;
    case 6:
      put_u32(&out, static_cast<uint32_t>(c.bytes[i].size()));
      out += c.bytes[i];
      break;
    default:
      out = c.bytes[i];  // INT96, FIXED_LEN_BYTE_ARRAY: raw bytes
  }
  return out;
}

std::string plain_values(const TestColumn& c, size_t begin, size_t end) {
  if (c.type == kBoolean) {
    std::string out((end - begin + 7) / 8, '\0');
    for (size_t i = begin; i < end; ++i) {
      if (c.ints[i])
        out[(i - begin) / 8] = static_cast<char>(out[(i - begin) / 8] | (1 << ((i - begin) % 8)));
    }
    return out;
  }
  std::string out;
  for (size_t i = begin; i < end; ++i) out += plain_value(c, i);
  return out;
}

std::string compress(int32_t codec, const std::string& in) {
  switch (codec) {
    case 0:
      return in;
    case 1: {
      size_t n = snappy_max_compressed_length(in.size());
      std::string out(n, '\0');
      if (snappy_compress(in.data(), in.size(), out.data(), &n) != SNAPPY_OK) {
        throw std::runtime_error("snappy_compress failed");
      }
      out.resize(n);
      return out;
    }
    case 2: {
      z_stream zs{};
      if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
        throw std::runtime_error("deflateInit2 failed");
      }
      std::string out(deflateBound(&zs, in.size()) + 32, '\0');
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
      zs.avail_in = static_cast<uInt>(in.size());
      zs.next_out = reinterpret_cast<Bytef*>(out.data());
      zs.avail_out = static_cast<uInt>(out.size());
      int rc = deflate(&zs, Z_FINISH);
      out.resize(zs.total_out);
      deflateEnd(&zs);
      if (rc != Z_STREAM_END) throw std::runtime_error("deflate failed");
      return out;
    }
    case 6: {
      std::string out(ZSTD_compressBound(in.size()), '\0');
      size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 3);
      if (ZSTD_isError(n)) throw std::runtime_error("ZSTD_compress failed");
      out.resize(n);
      return out;
    }
    default:
      throw std::runtime_error("test writer: unknown codec");
  }
}

// Levels and value positions of one column, per level entry.
struct Entries {
  std::vector<uint32_t> def, rep;
  std::vector<int64_t> value;     // index into the column's values, -1 for none
  std::vector<size_t> row_begin;  // first entry of each row, plus the end
  int max_def = 0, max_rep = 0;
};

Entries entries_of(const TestColumn& c, int64_t rows) {
  Entries e;
  int64_t next = 0;
  for (int64_t r = 0; r < rows; ++r) {
    e.row_begin.push_back(e.def.size());
    if (c.shape == TestShape::kRequired) {
      e.def.push_back(0);
      e.rep.push_back(0);
      e.value.push_back(next++);
    } else if (c.shape == TestShape::kOptional) {
      bool null = !c.nulls.empty() && c.nulls[static_cast<size_t>(r)];
      e.def.push_back(null ? 0 : 1);
      e.rep.push_back(0);
      e.value.push_back(null ? -1 : next++);
    } else {
      int64_t n = c.list_lengths[static_cast<size_t>(r)];
      if (n <= 0) {
        e.def.push_back(n < 0 ? 0 : 1);
        e.rep.push_back(0);
        e.value.push_back(-1);
      }
      for (int64_t k = 0; k < n; ++k) {
        e.def.push_back(3);
        e.rep.push_back(k == 0 ? 0 : 1);
        e.value.push_back(next++);
      }
    }
  }
  e.row_begin.push_back(e.def.size());
  e.max_def = c.shape == TestShape::kRequired ? 0 : c.shape == TestShape::kOptional ? 1 : 3;
  e.max_rep = c.shape == TestShape::kList ? 1 : 0;
  return e;
}

struct ChunkInfo {
  int64_t offset = 0, dictionary_offset = -1, num_values = 0;
  int64_t compressed = 0, uncompressed = 0;
  std::vector<int32_t> encodings;
};

class FileWriter {
 public:
  FileWriter(const std::vector<TestColumn>& columns, int64_t rows, const TestWriteOptions& o)
      : columns_(columns), rows_(rows), o_(o) {}

  std::vector<uint8_t> write() {
    out_ = "PAR1";
    std::vector<Entries> entries;
    for (const TestColumn& c : columns_) entries.push_back(entries_of(c, rows_));
    int64_t group = o_.rows_per_row_group > 0 ? o_.rows_per_row_group : std::max<int64_t>(rows_, 1);
    std::vector<std::vector<ChunkInfo>> row_groups;
    std::vector<int64_t> group_rows;
    for (int64_t r0 = 0; r0 < rows_ || (r0 == 0 && rows_ == 0); r0 += group) {
      int64_t r1 = std::min(rows_, r0 + group);
      std::vector<ChunkInfo> chunks;
      for (size_t c = 0; c < columns_.size(); ++c) {
        chunks.push_back(write_chunk(columns_[c], entries[c], r0, r1));
      }
      row_groups.push_back(std::move(chunks));
      group_rows.push_back(r1 - r0);
      if (rows_ == 0) break;
    }
    std::string footer = footer_bytes(row_groups, group_rows);
    out_ += footer;
    put_u32(&out_, static_cast<uint32_t>(footer.size()));
    out_ += "PAR1";
    return std::vector<uint8_t>(out_.begin(), out_.end());
  }

 private:
  void page(Thrift& header, const std::string& body, int64_t uncompressed, ChunkInfo* chunk) {
    std::string h = header.finish();
    out_ += h;
    out_ += body;
    chunk->compressed += static_cast<int64_t>(h.size() + body.size());
    chunk->uncompressed += static_cast<int64_t>(h.size()) + uncompressed;
  }

  ChunkInfo write_chunk(const TestColumn& c, const Entries& e, int64_t r0, int64_t r1) {
    ChunkInfo chunk;
    chunk.offset = static_cast<int64_t>(out_.size());
    const size_t e0 = e.row_begin[static_cast<size_t>(r0)];
    const size_t e1 = e.row_begin[static_cast<size_t>(r1)];
    chunk.num_values = static_cast<int64_t>(e1 - e0);
    std::map<std::string, uint32_t> dict;
    if (c.dictionary) {
      std::string dict_plain;
      for (size_t i = e0; i < e1; ++i) {
        if (e.value[i] < 0) continue;
        std::string v = plain_value(c, static_cast<size_t>(e.value[i]));
        if (dict.emplace(v, static_cast<uint32_t>(dict.size())).second) dict_plain += v;
      }
      chunk.dictionary_offset = chunk.offset;
      Thrift h;
      h.i32(1, 2);  // DICTIONARY_PAGE
      h.i32(2, static_cast<int64_t>(dict_plain.size()));
      std::string body = compress(o_.codec, dict_plain);
      h.i32(3, static_cast<int64_t>(body.size()));
      h.begin_struct(7);
      h.i32(1, static_cast<int64_t>(dict.size()));
      h.i32(2, o_.data_page_v2 ? 0 : 2);  // PLAIN (v2 style) or PLAIN_DICTIONARY
      h.end_struct();
      page(h, body, static_cast<int64_t>(dict_plain.size()), &chunk);
      chunk.encodings.push_back(o_.data_page_v2 ? 0 : 2);
    }
    const int32_t encoding = c.encoding_override >= 0 ? c.encoding_override
                             : c.dictionary           ? (o_.data_page_v2 ? 8 : 2)
                                                      : 0;
    chunk.encodings.push_back(encoding);
    chunk.encodings.push_back(3);  // RLE levels
    int64_t per_page = o_.rows_per_page > 0 ? o_.rows_per_page : std::max<int64_t>(r1 - r0, 1);
    int64_t data_page_offset = -1;
    for (int64_t p0 = r0; p0 < r1 || (p0 == r0 && r0 == r1); p0 += per_page) {
      int64_t p1 = std::min(r1, p0 + per_page);
      if (data_page_offset < 0) data_page_offset = static_cast<int64_t>(out_.size());
      write_data_page(c, e, p0, p1, dict, encoding, &chunk);
      if (r0 == r1) break;
    }
    data_page_offset_.push_back(data_page_offset);
    return chunk;
  }

  void write_data_page(const TestColumn& c, const Entries& e, int64_t p0, int64_t p1,
                       const std::map<std::string, uint32_t>& dict, int32_t encoding,
                       ChunkInfo* chunk) {
    const size_t a = e.row_begin[static_cast<size_t>(p0)];
    const size_t b = e.row_begin[static_cast<size_t>(p1)];
    std::vector<uint32_t> def(e.def.begin() + a, e.def.begin() + b);
    std::vector<uint32_t> rep(e.rep.begin() + a, e.rep.begin() + b);
    size_t first_value = 0, last_value = 0, nulls = 0;
    bool any = false;
    for (size_t i = a; i < b; ++i) {
      if (e.value[i] < 0) {
        ++nulls;
        continue;
      }
      if (!any) first_value = static_cast<size_t>(e.value[i]);
      last_value = static_cast<size_t>(e.value[i]) + 1;
      any = true;
    }
    std::string values;
    if (c.dictionary) {
      std::vector<uint32_t> indices;
      for (size_t v = first_value; v < last_value; ++v)
        indices.push_back(dict.at(plain_value(c, v)));
      int width = bit_width(dict.empty() ? 0 : dict.size() - 1);
      values.push_back(static_cast<char>(width));
      values += rle_hybrid(indices, width);
    } else {
      values = plain_values(c, first_value, last_value);
    }
    std::string rep_bytes =
        e.max_rep > 0 ? rle_hybrid(rep, bit_width(static_cast<uint64_t>(e.max_rep))) : "";
    std::string def_bytes =
        e.max_def > 0 ? rle_hybrid(def, bit_width(static_cast<uint64_t>(e.max_def))) : "";
    const int64_t num_values = static_cast<int64_t>(b - a);
    Thrift h;
    if (!o_.data_page_v2) {
      std::string body;
      if (e.max_rep > 0) {
        put_u32(&body, static_cast<uint32_t>(rep_bytes.size()));
        body += rep_bytes;
      }
      if (e.max_def > 0) {
        put_u32(&body, static_cast<uint32_t>(def_bytes.size()));
        body += def_bytes;
      }
      body += values;
      std::string compressed = compress(o_.codec, body);
      h.i32(1, 0);  // DATA_PAGE
      h.i32(2, static_cast<int64_t>(body.size()));
      h.i32(3, static_cast<int64_t>(compressed.size()));
      h.begin_struct(5);
      h.i32(1, num_values);
      h.i32(2, encoding);
      h.i32(3, 3);
      h.i32(4, 3);
      h.end_struct();
      page(h, compressed, static_cast<int64_t>(body.size()), chunk);
    } else {
      std::string compressed = compress(o_.codec, values);
      std::string levels = rep_bytes + def_bytes;
      h.i32(1, 3);  // DATA_PAGE_V2
      h.i32(2, static_cast<int64_t>(levels.size() + values.size()));
      h.i32(3, static_cast<int64_t>(levels.size() + compressed.size()));
      h.begin_struct(8);
      h.i32(1, num_values);
      h.i32(2, static_cast<int64_t>(nulls));
      h.i32(3, p1 - p0);
      h.i32(4, encoding);
      h.i32(5, static_cast<int64_t>(def_bytes.size()));
      h.i32(6, static_cast<int64_t>(rep_bytes.size()));
      h.boolean(7, o_.codec != 0);
      h.end_struct();
      page(h, levels + compressed, static_cast<int64_t>(levels.size() + values.size()), chunk);
    }
  }

  void schema(Thrift& t) {
    size_t elements = 1;
    for (const TestColumn& c : columns_) elements += c.shape == TestShape::kList ? 3 : 1;
    t.begin_list(2, kStruct, elements);
    t.begin_list_struct();
    t.binary(4, "schema");
    t.i32(5, static_cast<int64_t>(columns_.size()));
    t.end_struct();
    for (const TestColumn& c : columns_) {
      auto leaf = [&](const std::string& name, int repetition) {
        t.begin_list_struct();
        t.i32(1, c.type);
        if (c.type == 7) t.i32(2, c.type_length);
        t.i32(3, repetition);
        t.binary(4, name);
        if (c.type == 6) t.i32(6, 0);  // UTF8
        t.end_struct();
      };
      if (c.shape != TestShape::kList) {
        leaf(c.name, c.shape == TestShape::kRequired ? 0 : 1);
        continue;
      }
      t.begin_list_struct();
      t.i32(3, 1);
      t.binary(4, c.name);
      t.i32(5, 1);
      t.i32(6, 3);  // LIST
      t.begin_struct(10);
      t.begin_struct(3);  // LogicalType.LIST (empty struct)
      t.end_struct();
      t.end_struct();
      t.end_struct();
      t.begin_list_struct();
      t.i32(3, 2);
      t.binary(4, "list");
      t.i32(5, 1);
      t.end_struct();
      leaf("element", 1);
    }
  }

  std::string footer_bytes(const std::vector<std::vector<ChunkInfo>>& groups,
                           const std::vector<int64_t>& group_rows) {
    Thrift t;
    t.i32(1, 2);
    schema(t);
    const bool claimed = o_.claimed_rows >= 0;
    t.i64(3, claimed ? o_.claimed_rows : rows_);
    t.begin_list(4, kStruct, groups.size());
    size_t chunk_index = 0;
    for (size_t g = 0; g < groups.size(); ++g) {
      t.begin_list_struct();
      t.begin_list(1, kStruct, groups[g].size());
      int64_t total = 0;
      for (size_t c = 0; c < groups[g].size(); ++c) {
        const ChunkInfo& k = groups[g][c];
        const TestColumn& col = columns_[c];
        total += k.uncompressed;
        t.begin_list_struct();
        t.i64(2, k.offset);
        t.begin_struct(3);
        t.i32(1, col.type);
        t.begin_list(2, kI32, k.encodings.size());
        for (int32_t enc : k.encodings) t.list_i32(enc);
        std::vector<std::string> path{col.name};
        if (col.shape == TestShape::kList) path = {col.name, "list", "element"};
        t.begin_list(3, kBinary, path.size());
        for (const std::string& p : path) t.list_binary(p);
        t.i32(4, o_.codec_override >= 0 ? o_.codec_override : o_.codec);
        t.i64(5, claimed ? o_.claimed_rows : k.num_values);
        t.i64(6, k.uncompressed);
        t.i64(7, k.compressed);
        t.i64(9, data_page_offset_[chunk_index++]);
        if (k.dictionary_offset >= 0) t.i64(11, k.dictionary_offset);
        t.end_struct();
        t.end_struct();
      }
      t.i64(2, total);
      t.i64(3, claimed ? o_.claimed_rows : group_rows[g]);
      t.end_struct();
    }
    t.begin_list(5, kStruct, 1);  // key_value_metadata: skipped by the reader
    t.begin_list_struct();
    t.binary(1, "trajcat.test");
    t.binary(2, "written by parquet_test_writer");
    t.end_struct();
    t.binary(6, "trajcat parquet_test_writer");
    return t.finish();
  }

  const std::vector<TestColumn>& columns_;
  int64_t rows_;
  TestWriteOptions o_;
  std::string out_;
  std::vector<int64_t> data_page_offset_;
};

}  // namespace

std::vector<uint8_t> write_test_parquet(const std::vector<TestColumn>& columns, int64_t num_rows,
                                        const TestWriteOptions& options) {
  return FileWriter(columns, num_rows, options).write();
}

void write_test_parquet_file(const std::string& path, const std::vector<TestColumn>& columns,
                             int64_t num_rows, const TestWriteOptions& options) {
  std::vector<uint8_t> bytes = write_test_parquet(columns, num_rows, options);
  std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

TestColumn int64_column(const std::string& name, std::vector<int64_t> values, bool dictionary) {
  TestColumn c;
  c.name = name;
  c.type = kInt64;
  c.shape = TestShape::kOptional;  // as pyarrow writes them
  c.ints = std::move(values);
  c.dictionary = dictionary;
  return c;
}

TestColumn double_column(const std::string& name, std::vector<double> values, bool dictionary) {
  TestColumn c;
  c.name = name;
  c.type = kDouble;
  c.shape = TestShape::kOptional;
  c.reals = std::move(values);
  c.dictionary = dictionary;
  return c;
}

TestColumn float_column(const std::string& name, std::vector<double> values, bool dictionary) {
  TestColumn c = double_column(name, std::move(values), dictionary);
  c.type = kFloat;
  return c;
}

TestColumn string_column(const std::string& name, std::vector<std::string> values,
                         bool dictionary) {
  TestColumn c;
  c.name = name;
  c.type = 6;
  c.shape = TestShape::kOptional;
  c.bytes = std::move(values);
  c.dictionary = dictionary;
  return c;
}

TestColumn float_list_column(const std::string& name, std::vector<double> values, int64_t width,
                             bool dictionary) {
  TestColumn c;
  c.name = name;
  c.type = kFloat;
  c.shape = TestShape::kList;
  c.list_lengths.assign(values.size() / static_cast<size_t>(width), width);
  c.reals = std::move(values);
  c.dictionary = dictionary;
  return c;
}

TestColumn string_list_column(const std::string& name,
                              const std::vector<std::vector<std::string>>& rows, bool dictionary) {
  TestColumn c;
  c.name = name;
  c.type = 6;
  c.shape = TestShape::kList;
  for (const auto& row : rows) {
    c.list_lengths.push_back(static_cast<int64_t>(row.size()));
    c.bytes.insert(c.bytes.end(), row.begin(), row.end());
  }
  c.dictionary = dictionary;
  return c;
}

}  // namespace trajcat::testing
