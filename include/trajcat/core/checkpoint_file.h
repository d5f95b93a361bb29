#pragma once
/// A checksummed container for checkpoints: named JSON documents and named binary blobs
/// (model and optimizer state serialized by libtorch, RNG state, normalizer statistics).
///
/// Layout (little-endian):
///   "TJCKPT01"                      8-byte magic
///   u64 index_size, index JSON      {"sections": [{"name", "kind": "json"|"blob", "offset",
///                                    "size", "crc32"}], "format_version": 1}
///   section payloads                back to back, offsets relative to the payload start
///   u32 crc32 of everything above, "TJCKEND1"
/// Written atomically (temp + fsync + rename). open() verifies magic, sizes, the whole-file CRC
/// and every section's CRC before returning, so a truncated, bit-flipped or foreign file is a
/// trajcat::Error naming the file and what failed — a corrupt checkpoint is never half-loaded.

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace trajcat {

class CheckpointWriter {
 public:
  void put_json(const std::string& name, nlohmann::json value);
  void put_blob(const std::string& name, std::string bytes);
  /// Serializes everything and writes `path` atomically. Throws trajcat::Error.
  void write(const std::string& path) const;
  /// The serialized bytes (what write() puts on disk).
  std::string serialize() const;

 private:
  std::map<std::string, nlohmann::json> json_;
  std::map<std::string, std::string> blobs_;
};

class CheckpointReader {
 public:
  /// Reads and verifies `path`. Throws trajcat::Error on a missing, truncated or corrupt file.
  static CheckpointReader open(const std::string& path);
  /// Verifies and parses in-memory bytes; `name` is used in error messages.
  static CheckpointReader from_bytes(std::string bytes, const std::string& name);

  bool has(const std::string& name) const;
  /// Throws trajcat::Error naming the file and section when absent or of the other kind.
  const nlohmann::json& json(const std::string& name) const;
  const std::string& blob(const std::string& name) const;
  std::vector<std::string> names() const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::map<std::string, nlohmann::json> json_;
  std::map<std::string, std::string> blobs_;
};

/// CRC-32 (zlib polynomial) of `bytes`.
uint32_t crc32_of(const std::string& bytes);

}  // namespace trajcat
