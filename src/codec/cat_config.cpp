#include "trajcat/codec/cat_config.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::codec {

using Json = nlohmann::json;

const char* to_string(PosEncoding value) {
  return value == PosEncoding::kFrope ? "frope" : "learned";
}
const char* to_string(DecoderMask value) {
  return value == DecoderMask::kCausal ? "causal" : "full";
}
const char* to_string(LatentNorm value) { return value == LatentNorm::kRms ? "rms" : "none"; }
const char* to_string(DispersiveDistance value) {
  return value == DispersiveDistance::kCosine ? "cosine" : "l2";
}

PosEncoding parse_pos_encoding(const std::string& text) {
  if (text == "frope") return PosEncoding::kFrope;
  if (text == "learned") return PosEncoding::kLearned;
  fail("CAT config: pos_encoding must be \"frope\" or \"learned\", got \"{}\"", text);
}
DecoderMask parse_decoder_mask(const std::string& text) {
  if (text == "causal") return DecoderMask::kCausal;
  if (text == "full") return DecoderMask::kFull;
  fail("CAT config: decoder_mask must be \"causal\" or \"full\", got \"{}\"", text);
}
LatentNorm parse_latent_norm(const std::string& text) {
  if (text == "rms") return LatentNorm::kRms;
  if (text == "none") return LatentNorm::kNone;
  fail("CAT config: latent_norm must be \"rms\" or \"none\", got \"{}\"", text);
}
DispersiveDistance parse_dispersive_distance(const std::string& text) {
  if (text == "cosine") return DispersiveDistance::kCosine;
  if (text == "l2") return DispersiveDistance::kL2;
  fail("CAT config: dispersive_distance must be \"cosine\" or \"l2\", got \"{}\"", text);
}

namespace {

void check_at_least(const char* field, int64_t value, int64_t minimum) {
  TRAJCAT_CHECK(value >= minimum, "CAT config: {} must be >= {}, got {}", field, minimum, value);
}

int64_t read_integer(const Json& value, const char* field) {
  TRAJCAT_CHECK(value.is_number_integer(), "CAT config: field '{}' must be an integer, got {}",
                field, value.dump());
  return value.get<int64_t>();
}

double read_number(const Json& value, const char* field) {
  TRAJCAT_CHECK(value.is_number(), "CAT config: field '{}' must be a number, got {}", field,
                value.dump());
  return value.get<double>();
}

std::string read_string(const Json& value, const char* field) {
  TRAJCAT_CHECK(value.is_string(), "CAT config: field '{}' must be a string, got {}", field,
                value.dump());
  return value.get<std::string>();
}

bool read_switch(const Json& value, const char* field) {
  if (value.is_boolean()) return value.get<bool>();
  if (value.is_string() && value.get<std::string>() == "on") return true;
  if (value.is_string() && value.get<std::string>() == "off") return false;
  fail("CAT config: field '{}' must be true/false or \"on\"/\"off\", got {}", field, value.dump());
}

}  // namespace

void CatConfig::validate(bool require_action_dim) const {
  check_at_least("action_dim", action_dim, require_action_dim ? 1 : 0);
  check_at_least("num_latents (K)", num_latents, 1);
  check_at_least("latent_dim", latent_dim, 0);
  check_at_least("d_model", d_model, 1);
  check_at_least("heads", heads, 1);
  TRAJCAT_CHECK(d_model % heads == 0,
                "CAT config: d_model must be divisible by heads, got d_model {} and heads {}",
                d_model, heads);
  TRAJCAT_CHECK((d_model / heads) % 2 == 0,
                "CAT config: head dimension d_model / heads must be even (rotary pairs), got {}",
                d_model / heads);
  check_at_least("encoder_layers", encoder_layers, 1);
  check_at_least("decoder_layers", decoder_layers, 1);
  check_at_least("ffn_mult", ffn_mult, 1);
  check_at_least("max_length", max_length, 1);
  TRAJCAT_CHECK(std::isfinite(time_scale) && time_scale > 0,
                "CAT config: time_scale must be finite and > 0, got {}", time_scale);
  TRAJCAT_CHECK(std::isfinite(latent_span_s) && latent_span_s >= 0,
                "CAT config: latent_span_s must be finite and >= 0 seconds, got {}", latent_span_s);
  TRAJCAT_CHECK(std::isfinite(rope_base) && rope_base > 1,
                "CAT config: rope_base must be finite and > 1, got {}", rope_base);
  TRAJCAT_CHECK(std::isfinite(lambda) && lambda >= 0,
                "CAT config: lambda must be finite and >= 0, got {}", lambda);
  TRAJCAT_CHECK(std::isfinite(eta) && eta > 0, "CAT config: eta must be finite and > 0, got {}",
                eta);
  TRAJCAT_CHECK(!(latent_norm == LatentNorm::kNone &&
                  dispersive_distance == DispersiveDistance::kL2 && lambda > 0),
                "CAT config: latent_norm \"none\" with dispersive_distance \"l2\" and lambda {} "
                "> 0 is refused: the regularizer is unbounded below when latents can grow (the "
                "model inflates them and reconstruction collapses); use latent_norm \"rms\", "
                "dispersive_distance \"cosine\" or lambda 0",
                lambda);
}

Json CatConfig::to_json() const {
  return Json{
      {"action_dim", action_dim},
      {"num_latents", num_latents},
      {"latent_dim", latent_dim},
      {"d_model", d_model},
      {"heads", heads},
      {"encoder_layers", encoder_layers},
      {"decoder_layers", decoder_layers},
      {"ffn_mult", ffn_mult},
      {"pos_encoding", to_string(pos_encoding)},
      {"time_scale", time_scale},
      {"rope_base", rope_base},
      {"max_length", max_length},
      {"latent_span_s", latent_span_s},
      {"decoder_mask", to_string(decoder_mask)},
      {"freq_conditioning", freq_conditioning},
      {"query_time_embedding", query_time_embedding},
      {"latent_norm", to_string(latent_norm)},
      {"dispersive_distance", to_string(dispersive_distance)},
      {"lambda", lambda},
      {"eta", eta},
  };
}

CatConfig CatConfig::from_json(const Json& json) {
  TRAJCAT_CHECK(json.is_object(), "CAT config: expected a JSON object, got {}", json.type_name());
  CatConfig c;
  const Json defaults = c.to_json();
  for (const auto& item : json.items()) {
    const std::string& key = item.key();
    const Json& v = item.value();
    const char* k = key.c_str();
    TRAJCAT_CHECK(defaults.contains(key), "CAT config: unknown field '{}'", key);
    if (key == "action_dim") c.action_dim = read_integer(v, k);
    if (key == "num_latents") c.num_latents = read_integer(v, k);
    if (key == "latent_dim") c.latent_dim = read_integer(v, k);
    if (key == "d_model") c.d_model = read_integer(v, k);
    if (key == "heads") c.heads = read_integer(v, k);
    if (key == "encoder_layers") c.encoder_layers = read_integer(v, k);
    if (key == "decoder_layers") c.decoder_layers = read_integer(v, k);
    if (key == "ffn_mult") c.ffn_mult = read_integer(v, k);
    if (key == "pos_encoding") c.pos_encoding = parse_pos_encoding(read_string(v, k));
    if (key == "time_scale") c.time_scale = read_number(v, k);
    if (key == "rope_base") c.rope_base = read_number(v, k);
    if (key == "max_length") c.max_length = read_integer(v, k);
    if (key == "latent_span_s") c.latent_span_s = read_number(v, k);
    if (key == "decoder_mask") c.decoder_mask = parse_decoder_mask(read_string(v, k));
    if (key == "freq_conditioning") c.freq_conditioning = read_switch(v, k);
    if (key == "query_time_embedding") c.query_time_embedding = read_switch(v, k);
    if (key == "latent_norm") c.latent_norm = parse_latent_norm(read_string(v, k));
    if (key == "dispersive_distance") {
      c.dispersive_distance = parse_dispersive_distance(read_string(v, k));
    }
    if (key == "lambda") c.lambda = read_number(v, k);
    if (key == "eta") c.eta = read_number(v, k);
  }
  c.validate(/*require_action_dim=*/false);
  return c;
}

CatConfig CatConfig::preset(const std::string& name) {
  CatConfig c;
  if (name == "tiny") {
    c.d_model = 32;
    c.heads = 2;
    c.encoder_layers = 1;
    c.decoder_layers = 1;
  } else if (name == "small") {
    c.d_model = 128;
    c.heads = 4;
    c.encoder_layers = 4;
    c.decoder_layers = 4;
  } else if (name == "paper") {
    c.d_model = 512;
    c.heads = 8;
    c.encoder_layers = 8;
    c.decoder_layers = 8;
  } else {
    fail("CAT config: unknown preset \"{}\", expected tiny, small or paper", name);
  }
  return c;
}

}  // namespace trajcat::codec
