#include <cstring>

#include <nlohmann/json.hpp>

#include "fuzz/targets.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::fuzz {
namespace {

constexpr size_t kMagic = 8;  // "TJCKPT01" and "TJCKEND1"

void read_container(const std::string& bytes) {
  try {
    CheckpointReader r = CheckpointReader::from_bytes(bytes, "fuzz.ckpt");
    for (const std::string& name : r.names()) {
      try {
        (void)r.json(name).dump();
      } catch (const Error&) {
      }
      try {
        (void)r.blob(name).size();
      } catch (const Error&) {
      }
    }
  } catch (const Error&) {
  }
}

/// The same bytes with the whole-file CRC-32 recomputed, so that mutations of the index and
/// of the section table get past the first checksum and reach the JSON index parser and the
/// bounds checks behind it (a mutated payload still fails its own section checksum).
std::string with_valid_file_crc(std::string bytes) {
  if (bytes.size() < kMagic + 8 + 4 + kMagic) return bytes;
  const size_t body = bytes.size() - kMagic - 4;
  const uint32_t crc = crc32_of(bytes.substr(0, body));
  for (int i = 0; i < 4; ++i) bytes[body + i] = static_cast<char>((crc >> (8 * i)) & 0xff);
  return bytes;
}

}  // namespace

int checkpoint(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  read_container(bytes);
  read_container(with_valid_file_crc(bytes));
  return 0;
}

}  // namespace trajcat::fuzz
