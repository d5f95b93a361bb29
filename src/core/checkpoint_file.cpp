#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/message_text.h"

#include <zlib.h>

#include <cstring>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

constexpr char kMagic[] = "TJCKPT01";
constexpr char kEndMagic[] = "TJCKEND1";
constexpr size_t kMagicSize = 8;
constexpr int kFormatVersion = 1;

void append_u64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void append_u32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
uint64_t read_u64(const std::string& in, size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<uint64_t>(static_cast<uint8_t>(in[at + i])) << (8 * i);
  return v;
}
uint32_t read_u32(const std::string& in, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<uint32_t>(static_cast<uint8_t>(in[at + i])) << (8 * i);
  return v;
}

uint32_t crc32_range(const char* data, size_t size) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  while (size > 0) {
    uInt chunk = static_cast<uInt>(std::min<size_t>(size, 1u << 30));
    crc = ::crc32(crc, reinterpret_cast<const Bytef*>(data), chunk);
    data += chunk;
    size -= chunk;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace

uint32_t crc32_of(const std::string& bytes) { return crc32_range(bytes.data(), bytes.size()); }

void CheckpointWriter::put_json(const std::string& name, nlohmann::json value) {
  TRAJCAT_CHECK(!blobs_.count(name), "checkpoint section '{}' already holds a blob", name);
  json_[name] = std::move(value);
}

void CheckpointWriter::put_blob(const std::string& name, std::string bytes) {
  TRAJCAT_CHECK(!json_.count(name), "checkpoint section '{}' already holds JSON", name);
  blobs_[name] = std::move(bytes);
}

std::string CheckpointWriter::serialize() const {
  std::string payload;
  nlohmann::json sections = nlohmann::json::array();
  auto add = [&](const std::string& name, const char* kind, const std::string& bytes) {
    sections.push_back({{"name", name},
                        {"kind", kind},
                        {"offset", payload.size()},
                        {"size", bytes.size()},
                        {"crc32", crc32_of(bytes)}});
    payload += bytes;
  };
  for (const auto& [name, value] : json_) add(name, "json", value.dump());
  for (const auto& [name, bytes] : blobs_) add(name, "blob", bytes);
  std::string index =
      nlohmann::json{{"format_version", kFormatVersion}, {"sections", sections}}.dump();

  std::string out(kMagic, kMagicSize);
  append_u64(out, index.size());
  out += index;
  out += payload;
  append_u32(out, crc32_of(out));
  out.append(kEndMagic, kMagicSize);
  return out;
}

void CheckpointWriter::write(const std::string& path) const {
  write_file_atomic(path, serialize());
}

CheckpointReader CheckpointReader::open(const std::string& path) {
  return from_bytes(read_file(path), path);
}

CheckpointReader CheckpointReader::from_bytes(std::string bytes, const std::string& name) {
  CheckpointReader r;
  r.path_ = name;
  const size_t min_size = kMagicSize + 8 + 4 + kMagicSize;
  TRAJCAT_CHECK(bytes.size() >= min_size && std::memcmp(bytes.data(), kMagic, kMagicSize) == 0,
                "'{}' is not a trajcat checkpoint (bad magic or too short: {} bytes)", name,
                bytes.size());
  TRAJCAT_CHECK(std::memcmp(bytes.data() + bytes.size() - kMagicSize, kEndMagic, kMagicSize) == 0,
                "checkpoint '{}' is truncated (end marker missing)", name);
  const size_t body = bytes.size() - kMagicSize - 4;
  uint32_t stored = read_u32(bytes, body);
  uint32_t actual = crc32_range(bytes.data(), body);
  TRAJCAT_CHECK(stored == actual, "checkpoint '{}' is corrupt: checksum {:08x}, expected {:08x}",
                name, actual, stored);
  uint64_t index_size = read_u64(bytes, kMagicSize);
  const size_t payload_start = kMagicSize + 8 + index_size;
  TRAJCAT_CHECK(index_size <= body && payload_start <= body,
                "checkpoint '{}' is corrupt: index of {} bytes exceeds the file", name, index_size);
  nlohmann::json index;
  try {
    index = nlohmann::json::parse(bytes.begin() + kMagicSize + 8, bytes.begin() + payload_start);
    TRAJCAT_CHECK(index.value("format_version", 0) == kFormatVersion,
                  "checkpoint '{}': unsupported format_version {}", name,
                  index.value("format_version", 0));
    for (const auto& s : index.at("sections")) {
      const std::string section = s.at("name").get<std::string>();
      const uint64_t offset = s.at("offset").get<uint64_t>();
      const uint64_t size = s.at("size").get<uint64_t>();
      TRAJCAT_CHECK(offset <= body - payload_start && size <= body - payload_start - offset,
                    "checkpoint '{}': section '{}' lies outside the file", name, section);
      std::string data = bytes.substr(payload_start + offset, size);
      TRAJCAT_CHECK(crc32_of(data) == s.at("crc32").get<uint32_t>(),
                    "checkpoint '{}': section '{}' fails its checksum", name, section);
      if (s.at("kind").get<std::string>() == "json") {
        r.json_[section] = nlohmann::json::parse(data);
      } else {
        r.blobs_[section] = std::move(data);
      }
    }
  } catch (const nlohmann::json::exception& e) {
    fail("checkpoint '{}' has a malformed index: {}", name, describe_json_error(e));
  }
  return r;
}

bool CheckpointReader::has(const std::string& name) const {
  return json_.count(name) || blobs_.count(name);
}

const nlohmann::json& CheckpointReader::json(const std::string& name) const {
  auto it = json_.find(name);
  TRAJCAT_CHECK(it != json_.end(), "checkpoint '{}' has no JSON section '{}'", path_, name);
  return it->second;
}

const std::string& CheckpointReader::blob(const std::string& name) const {
  auto it = blobs_.find(name);
  TRAJCAT_CHECK(it != blobs_.end(), "checkpoint '{}' has no binary section '{}'", path_, name);
  return it->second;
}

std::vector<std::string> CheckpointReader::names() const {
  std::vector<std::string> out;
  for (const auto& [n, v] : json_) out.push_back(n);
  for (const auto& [n, v] : blobs_) out.push_back(n);
  return out;
}

}  // namespace trajcat
