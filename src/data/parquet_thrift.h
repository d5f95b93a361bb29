#pragma once
// Internal: a bounds-checked decoder for the Thrift compact protocol, the encoding of Parquet's
// footer (FileMetaData) and page headers. Every read checks the remaining bytes, collection
// sizes are capped by the bytes left (each element takes at least one), nesting is limited, and
// unknown fields are skipped, so corrupt input throws trajcat::Error instead of misbehaving.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::data::thrift {

/// Compact-protocol wire types.
enum WireType : uint8_t {
  kStop = 0,
  kTrue = 1,
  kFalse = 2,
  kByte = 3,
  kI16 = 4,
  kI32 = 5,
  kI64 = 6,
  kDouble = 7,
  kBinary = 8,
  kList = 9,
  kSet = 10,
  kMap = 11,
  kStruct = 12,
};

class CompactReader {
 public:
  /// `what` names the structure in error messages, e.g. "'x.parquet': footer".
  CompactReader(const uint8_t* data, size_t size, std::string what);

  size_t position() const { return pos_; }

  /// Reads a struct: calls on_field(field_id, wire_type) for each field until STOP; the
  /// callback must consume the value (with a typed read or skip(wire_type)).
  template <typename OnField>
  void read_struct(OnField&& on_field) {
    enter();
    int16_t last_id = 0;
    while (true) {
      uint8_t header = read_byte();
      uint8_t type = header & 0x0f;
      if (type == kStop) {
        if (header != 0) error("bad field header");
        break;
      }
      int delta = header >> 4;
      int16_t id = delta != 0 ? static_cast<int16_t>(last_id + delta) : read_field_id();
      last_id = id;
      on_field(id, type);
    }
    leave();
  }

  /// Reads a list or set: calls on_element(element_type) once per element.
  template <typename OnElement>
  void read_list(uint8_t wire_type, OnElement&& on_element) {
    uint8_t element_type = 0;
    int64_t count = read_list_header(wire_type, &element_type);
    enter();
    for (int64_t i = 0; i < count; ++i) on_element(element_type);
    leave();
  }

  int32_t read_i32(uint8_t wire_type);
  int64_t read_i64(uint8_t wire_type);
  /// A bool field (value carried in the wire type) or a bool list element (one byte).
  bool read_bool(uint8_t wire_type, bool list_element = false);
  std::string read_binary(uint8_t wire_type);
  std::vector<std::string> read_string_list(uint8_t wire_type);
  std::vector<int32_t> read_i32_list(uint8_t wire_type);
  /// Skips a value of any wire type (a list element when `list_element`).
  void skip(uint8_t wire_type, bool list_element = false);

  [[noreturn]] void error(const std::string& message) const;

 private:
  uint8_t read_byte();
  uint64_t read_varint();
  int64_t read_zigzag();
  int16_t read_field_id();
  int64_t read_list_header(uint8_t wire_type, uint8_t* element_type);
  void expect(uint8_t wire_type, uint8_t expected, const char* name) const;
  void enter();
  void leave() { --depth_; }

  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  int depth_ = 0;
  std::string what_;
};

}  // namespace trajcat::data::thrift
