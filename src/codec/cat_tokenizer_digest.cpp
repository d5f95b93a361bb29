#include "trajcat/codec/cat_tokenizer_digest.h"

#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/file_digest.h"

namespace trajcat::codec {

std::string cat_tokenizer_digest(const std::string& path) {
  const CheckpointReader reader = CheckpointReader::open(path);
  std::string bytes;
  // Each section as name, length and content, so no two section lists hash alike.
  const auto add = [&bytes](const std::string& name, const std::string& content) {
    bytes += name + '\0' + std::to_string(content.size()) + '\0';
    bytes += content;
  };
  for (const char* name : {"config", "model"}) {
    TRAJCAT_CHECK(reader.has(name), "'{}' has no '{}' section: not a CAT tokenizer", path, name);
  }
  for (const char* name : {"config", "normalizer", "rate_units"}) {
    if (reader.has(name)) add(name, reader.json(name).dump());
  }
  add("model", reader.blob("model"));
  return sha256_hex(bytes);
}

}  // namespace trajcat::codec
