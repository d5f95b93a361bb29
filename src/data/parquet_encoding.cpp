#include "data/parquet_encoding.h"

#include <cstring>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

uint64_t read_uleb128(const uint8_t* data, size_t size, size_t* pos) {
  uint64_t value = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (*pos >= size) fail("RLE run header runs past the end of its data");
    uint8_t byte = data[(*pos)++];
    value |= static_cast<uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  fail("RLE run header longer than 10 bytes");
}

template <typename T>
T load_le(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // Parquet is little-endian, as are trajcat's targets
  return v;
}

void need(size_t size, size_t pos, uint64_t bytes, int64_t count, const char* what) {
  if (bytes > size - pos) {
    fail("PLAIN {} data: {} values need {} bytes but only {} are left", what, count, bytes,
         size - pos);
  }
}

}  // namespace

int bit_width_for(int64_t max_value) {
  int width = 0;
  while (max_value > 0) {
    ++width;
    max_value >>= 1;
  }
  return width;
}

void decode_rle_hybrid(const uint8_t* data, size_t size, int bit_width, int64_t count,
                       std::vector<uint32_t>* out) {
  if (bit_width < 0 || bit_width > 32) fail("RLE bit width {} is outside 0..32", bit_width);
  size_t pos = 0;
  int64_t remaining = count;
  const size_t value_bytes = static_cast<size_t>((bit_width + 7) / 8);
  while (remaining > 0) {
    uint64_t header = read_uleb128(data, size, &pos);
    if ((header & 1) == 0) {  // RLE run: count, then one value in value_bytes bytes
      uint64_t run = header >> 1;
      if (value_bytes > size - pos) fail("RLE run value runs past the end of its data");
      uint64_t value = 0;
      for (size_t i = 0; i < value_bytes; ++i)
        value |= static_cast<uint64_t>(data[pos + i]) << (8 * i);
      pos += value_bytes;
      if (bit_width < 32 && (value >> bit_width) != 0) {
        fail("RLE run value {} does not fit in {} bits", value, bit_width);
      }
      int64_t take = run < static_cast<uint64_t>(remaining) ? static_cast<int64_t>(run) : remaining;
      out->insert(out->end(), static_cast<size_t>(take), static_cast<uint32_t>(value));
      remaining -= take;
    } else {  // bit-packed run: (header >> 1) groups of 8 values, LSB first
      uint64_t groups = header >> 1;
      if (bit_width > 0 && groups > size - pos) {
        fail("bit-packed run of {} groups runs past the end of its data", groups);
      }
      uint64_t values = groups >= (1ull << 60) ? ~0ull : groups * 8;
      uint64_t bytes = groups * static_cast<uint64_t>(bit_width);
      if (bytes > size - pos) {
        fail("bit-packed run of {} groups runs past the end of its data", groups);
      }
      int64_t take =
          values < static_cast<uint64_t>(remaining) ? static_cast<int64_t>(values) : remaining;
      const uint8_t* p = data + pos;
      uint64_t mask = bit_width == 32 ? 0xffffffffull : ((1ull << bit_width) - 1);
      for (int64_t i = 0; i < take; ++i) {
        uint64_t bit = static_cast<uint64_t>(i) * static_cast<uint64_t>(bit_width);
        uint64_t word = 0;
        size_t first = static_cast<size_t>(bit / 8);
        for (size_t b = 0; b < 5 && first + b < bytes; ++b) {
          word |= static_cast<uint64_t>(p[first + b]) << (8 * b);
        }
        out->push_back(static_cast<uint32_t>((word >> (bit % 8)) & mask));
      }
      pos += static_cast<size_t>(bytes);
      remaining -= take;
    }
  }
}

size_t decode_plain(const uint8_t* data, size_t size, ParquetType type, int type_length,
                    int64_t count, ParquetValues* out) {
  size_t pos = 0;
  const uint64_t n = static_cast<uint64_t>(count);
  switch (type) {
    case ParquetType::kBoolean:
      need(size, pos, (n + 7) / 8, count, "BOOLEAN");
      for (uint64_t i = 0; i < n; ++i) out->ints.push_back((data[i / 8] >> (i % 8)) & 1);
      return static_cast<size_t>((n + 7) / 8);
    case ParquetType::kInt32:
      need(size, pos, n * 4, count, "INT32");
      for (uint64_t i = 0; i < n; ++i) out->ints.push_back(load_le<int32_t>(data + 4 * i));
      return static_cast<size_t>(n * 4);
    case ParquetType::kInt64:
      need(size, pos, n * 8, count, "INT64");
      for (uint64_t i = 0; i < n; ++i) out->ints.push_back(load_le<int64_t>(data + 8 * i));
      return static_cast<size_t>(n * 8);
    case ParquetType::kFloat:
      need(size, pos, n * 4, count, "FLOAT");
      for (uint64_t i = 0; i < n; ++i) out->reals.push_back(load_le<float>(data + 4 * i));
      return static_cast<size_t>(n * 4);
    case ParquetType::kDouble:
      need(size, pos, n * 8, count, "DOUBLE");
      for (uint64_t i = 0; i < n; ++i) out->reals.push_back(load_le<double>(data + 8 * i));
      return static_cast<size_t>(n * 8);
    case ParquetType::kByteArray:
      for (uint64_t i = 0; i < n; ++i) {
        need(size, pos, 4, count, "BYTE_ARRAY length");
        uint32_t length = load_le<uint32_t>(data + pos);
        pos += 4;
        if (length > size - pos) {
          fail("PLAIN BYTE_ARRAY value {} of {} bytes runs past the end ({} bytes left)", i, length,
               size - pos);
        }
        out->bytes.emplace_back(reinterpret_cast<const char*>(data + pos), length);
        pos += length;
      }
      return pos;
    case ParquetType::kFixedLenByteArray: {
      if (type_length <= 0) fail("FIXED_LEN_BYTE_ARRAY with type_length {}", type_length);
      uint64_t width = static_cast<uint64_t>(type_length);
      need(size, pos, n * width, count, "FIXED_LEN_BYTE_ARRAY");
      for (uint64_t i = 0; i < n; ++i) {
        out->bytes.emplace_back(reinterpret_cast<const char*>(data + i * width), width);
      }
      return static_cast<size_t>(n * width);
    }
    default:
      fail("physical type {} is not supported", to_string(type));
  }
}

}  // namespace trajcat::data
