// The codec registry: ActionCodec::save(), make_codec(), load_codec(), codec_names().

#include "trajcat/codec/action_codec.h"
#include "trajcat/core/message_text.h"

#include <string>
#include <vector>

#include "codec/codec_factories.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

constexpr const char* kFormat = "trajcat.codec";
constexpr int kVersion = 1;

struct Registration {
  const char* name;
  std::unique_ptr<ActionCodec> (*make)(const nlohmann::json& options);
  std::unique_ptr<ActionCodec> (*load)(const CheckpointReader& reader);
};

// ---------------------------------------------------------------------------------------------
// The registered codecs, in presentation order (codec_names() lists them in this order).
// To add a codec: define make_<name>_codec / load_<name>_codec (codec_factories.h) in its .cpp
// and add one line here. A CAT tokenizer checkpoint (no "codec" section, format kind
// "trajcat.cat") is loaded through the entry named "cat" once it is registered.
const Registration kRegistry[] = {
    {"raw", make_raw_codec, load_raw_codec},
    {"dct", make_dct_codec, load_dct_codec},
    {"bspline", make_bspline_codec, load_bspline_codec},
    {"fast", make_fast_codec, load_fast_codec},
    {"vq", make_vq_codec, load_vq_codec},
    {"cat", make_cat_codec, load_cat_codec},
};
// ---------------------------------------------------------------------------------------------

const Registration* find_codec(const std::string& name) {
  for (const Registration& r : kRegistry) {
    if (name == r.name) return &r;
  }
  return nullptr;
}

std::string names_list() {
  std::string out;
  for (const Registration& r : kRegistry) out += (out.empty() ? "" : ", ") + std::string(r.name);
  return out;
}

}  // namespace

void ActionCodec::set_inference_options(const nlohmann::json& options) {
  TRAJCAT_CHECK(options.is_object(), "{}: inference options must be a JSON object, got {}", name(),
                options.dump());
  TRAJCAT_CHECK(options.empty(),
                "{}: '{}' cannot be set on a fitted codec (it has no inference "
                "options)",
                name(), options.begin().key());
}

void ActionCodec::save(const std::string& path) const {
  TRAJCAT_CHECK(fitted(), "{} codec: save('{}') called before fit()", name(), path);
  CheckpointWriter writer;
  writer.put_json(
      "codec",
      {{"format", kFormat}, {"version", kVersion}, {"name", name()}, {"options", options()}});
  save_state(writer);
  writer.write(path);
}

std::unique_ptr<ActionCodec> make_codec(const std::string& name, const nlohmann::json& options) {
  const Registration* r = find_codec(name);
  TRAJCAT_CHECK(r != nullptr, "unknown codec '{}' (valid: {})", name, names_list());
  TRAJCAT_CHECK(options.is_object() || options.is_null(),
                "{} codec: options must be a JSON object, got {}", name, options.dump());
  return r->make(options.is_null() ? nlohmann::json::object() : options);
}

std::unique_ptr<ActionCodec> load_codec(const std::string& path) {
  return load_codec(CheckpointReader::open(path));
}

std::unique_ptr<ActionCodec> load_codec(const CheckpointReader& reader) {
  const std::string& path = reader.path();
  const Registration* r = nullptr;
  if (reader.has("codec")) {
    const nlohmann::json& section = reader.json("codec");
    TRAJCAT_CHECK(section.is_object() && section.value("format", "") == kFormat,
                  "'{}': the 'codec' section is not a {} header", path, kFormat);
    TRAJCAT_CHECK(section.contains("version") && section.at("version").is_number_integer() &&
                      section.at("version").get<int64_t>() == kVersion,
                  "'{}': codec file version {} is not supported (expected {})", path,
                  section.contains("version") ? section.at("version").dump() : "none", kVersion);
    TRAJCAT_CHECK(section.contains("name") && section.at("name").is_string(),
                  "'{}': the 'codec' section has no name", path);
    TRAJCAT_CHECK(section.contains("options") && section.at("options").is_object(),
                  "'{}': the 'codec' section has no options object", path);
    const std::string name = section.at("name").get<std::string>();
    r = find_codec(name);
    TRAJCAT_CHECK(r != nullptr, "'{}': unknown codec '{}' (valid: {})", path, name, names_list());
  } else if (reader.has("format") && reader.json("format").is_object() &&
             reader.json("format").value("kind", "") == "trajcat.cat") {
    r = find_codec("cat");
    TRAJCAT_CHECK(r != nullptr,
                  "'{}' is a CAT tokenizer checkpoint, but the cat codec is not registered", path);
  } else {
    fail("'{}' is a trajcat checkpoint but neither a codec file nor a CAT tokenizer", path);
  }
  try {
    return r->load(reader);
  } catch (const Error& e) {
    fail("'{}': {}", path, e.what());
  } catch (const nlohmann::json::exception& e) {
    fail("'{}': malformed {} codec state: {}", path, r->name, describe_json_error(e));
  }
}

std::vector<std::string> codec_names() {
  std::vector<std::string> out;
  for (const Registration& r : kRegistry) out.emplace_back(r.name);
  return out;
}

}  // namespace trajcat::codec
