#include "data/parquet_thrift.h"

#include <limits>
#include <utility>

#include "trajcat/core/error.h"

namespace trajcat::data::thrift {
namespace {

constexpr int kMaxDepth = 32;

const char* wire_name(uint8_t type) {
  switch (type) {
    case kTrue:
    case kFalse:
      return "bool";
    case kByte:
      return "byte";
    case kI16:
      return "i16";
    case kI32:
      return "i32";
    case kI64:
      return "i64";
    case kDouble:
      return "double";
    case kBinary:
      return "binary";
    case kList:
      return "list";
    case kSet:
      return "set";
    case kMap:
      return "map";
    case kStruct:
      return "struct";
    default:
      return "unknown";
  }
}

}  // namespace

CompactReader::CompactReader(const uint8_t* data, size_t size, std::string what)
    : data_(data), size_(size), what_(std::move(what)) {}

void CompactReader::error(const std::string& message) const {
  fail("{}: corrupt Thrift data at byte {} of {}: {}", what_, pos_, size_, message);
}

void CompactReader::enter() {
  if (++depth_ > kMaxDepth) error("structures nested deeper than 32 levels");
}

uint8_t CompactReader::read_byte() {
  if (pos_ >= size_) error("unexpected end of data");
  return data_[pos_++];
}

uint64_t CompactReader::read_varint() {
  uint64_t value = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    uint8_t byte = read_byte();
    if (shift == 63 && (byte & 0x7e) != 0) error("varint overflows 64 bits");
    value |= static_cast<uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  error("varint longer than 10 bytes");
}

int64_t CompactReader::read_zigzag() {
  uint64_t n = read_varint();
  return static_cast<int64_t>(n >> 1) ^ -static_cast<int64_t>(n & 1);
}

int16_t CompactReader::read_field_id() {
  int64_t id = read_zigzag();
  if (id < std::numeric_limits<int16_t>::min() || id > std::numeric_limits<int16_t>::max()) {
    error("field id out of range");
  }
  return static_cast<int16_t>(id);
}

void CompactReader::expect(uint8_t wire_type, uint8_t expected, const char* name) const {
  if (wire_type != expected) {
    error(fmt::format("expected a {} field, got wire type {} ({})", name, wire_type,
                      wire_name(wire_type)));
  }
}

int32_t CompactReader::read_i32(uint8_t wire_type) {
  if (wire_type != kI16 && wire_type != kByte) expect(wire_type, kI32, "i32");
  if (wire_type == kByte) return static_cast<int8_t>(read_byte());
  int64_t v = read_zigzag();
  if (v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max()) {
    error("i32 value out of range");
  }
  return static_cast<int32_t>(v);
}

int64_t CompactReader::read_i64(uint8_t wire_type) {
  if (wire_type == kI32 || wire_type == kI16 || wire_type == kByte) return read_i32(wire_type);
  expect(wire_type, kI64, "i64");
  return read_zigzag();
}

bool CompactReader::read_bool(uint8_t wire_type, bool list_element) {
  if (list_element) {
    expect(wire_type, kTrue, "bool");
    return read_byte() == kTrue;
  }
  if (wire_type != kTrue && wire_type != kFalse) expect(wire_type, kTrue, "bool");
  return wire_type == kTrue;
}

std::string CompactReader::read_binary(uint8_t wire_type) {
  expect(wire_type, kBinary, "binary");
  uint64_t length = read_varint();
  if (length > size_ - pos_) {
    error(
        fmt::format("string of {} bytes runs past the end ({} bytes left)", length, size_ - pos_));
  }
  std::string s(reinterpret_cast<const char*>(data_ + pos_), static_cast<size_t>(length));
  pos_ += static_cast<size_t>(length);
  return s;
}

int64_t CompactReader::read_list_header(uint8_t wire_type, uint8_t* element_type) {
  if (wire_type != kSet) expect(wire_type, kList, "list");
  uint8_t header = read_byte();
  *element_type = header & 0x0f;
  uint64_t count = header >> 4;
  if (count == 15) count = read_varint();
  // Every element takes at least one byte (a bool element one byte, an empty struct its STOP).
  if (count > size_ - pos_) {
    error(fmt::format("list claims {} elements but only {} bytes are left", count, size_ - pos_));
  }
  if (count > 0 && (*element_type == kStop || *element_type > kStruct)) {
    error(fmt::format("list of unknown element type {}", *element_type));
  }
  return static_cast<int64_t>(count);
}

std::vector<std::string> CompactReader::read_string_list(uint8_t wire_type) {
  std::vector<std::string> out;
  read_list(wire_type, [&](uint8_t t) { out.push_back(read_binary(t)); });
  return out;
}

std::vector<int32_t> CompactReader::read_i32_list(uint8_t wire_type) {
  std::vector<int32_t> out;
  read_list(wire_type, [&](uint8_t t) { out.push_back(read_i32(t)); });
  return out;
}

void CompactReader::skip(uint8_t wire_type, bool list_element) {
  switch (wire_type) {
    case kTrue:
    case kFalse:
      if (list_element) read_byte();
      return;
    case kByte:
      read_byte();
      return;
    case kI16:
    case kI32:
    case kI64:
      read_varint();
      return;
    case kDouble:
      if (size_ - pos_ < 8) error("double runs past the end");
      pos_ += 8;
      return;
    case kBinary: {
      uint64_t length = read_varint();
      if (length > size_ - pos_) error("binary runs past the end");
      pos_ += static_cast<size_t>(length);
      return;
    }
    case kList:
    case kSet:
      read_list(wire_type, [&](uint8_t t) { skip(t, true); });
      return;
    case kMap: {
      uint64_t count = read_varint();
      if (count == 0) return;
      if (count > size_ - pos_) error("map claims more entries than bytes left");
      uint8_t types = read_byte();
      enter();
      for (uint64_t i = 0; i < count; ++i) {
        skip(types >> 4, true);
        skip(types & 0x0f, true);
      }
      leave();
      return;
    }
    case kStruct:
      read_struct([&](int16_t, uint8_t t) { skip(t); });
      return;
    default:
      error(fmt::format("unknown wire type {}", wire_type));
  }
}

}  // namespace trajcat::data::thrift
