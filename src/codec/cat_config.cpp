#include "trajcat/codec/cat_config.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"

namespace trajcat::codec {

using Json = nlohmann::json;

namespace {

constexpr fields::Choice<PosEncoding> kPosEncodings[] = {{PosEncoding::kFrope, "frope"},
                                                         {PosEncoding::kLearned, "learned"},
                                                         {PosEncoding::kNone, "none"}};
constexpr fields::Choice<DecoderMask> kDecoderMasks[] = {{DecoderMask::kCausal, "causal"},
                                                         {DecoderMask::kFull, "full"}};
constexpr fields::Choice<LatentNorm> kLatentNorms[] = {{LatentNorm::kRms, "rms"},
                                                       {LatentNorm::kNone, "none"}};
constexpr fields::Choice<DispersiveDistance> kDistances[] = {
    {DispersiveDistance::kCosine, "cosine"}, {DispersiveDistance::kL2, "l2"}};

}  // namespace

/// The one list of CatConfig's fields (core/field_list.h): JSON form, reading, names.
template <class Self, class Fields>
static fields::For<Self, CatConfig> visit_fields(Self& c, Fields& f) {
  f("action_dim", c.action_dim);
  f("num_latents", c.num_latents);
  f("latent_dim", c.latent_dim);
  f("d_model", c.d_model);
  f("heads", c.heads);
  f("encoder_layers", c.encoder_layers);
  f("decoder_layers", c.decoder_layers);
  f("ffn_mult", c.ffn_mult);
  f("pos_encoding", c.pos_encoding, kPosEncodings);
  f("time_scale", c.time_scale);
  f("rope_base", c.rope_base);
  f("max_length", c.max_length);
  f("latent_span_s", c.latent_span_s);
  f("decoder_mask", c.decoder_mask, kDecoderMasks);
  f("freq_conditioning", c.freq_conditioning);
  f("query_time_embedding", c.query_time_embedding);
  f("latent_norm", c.latent_norm, kLatentNorms);
  f("dispersive_distance", c.dispersive_distance, kDistances);
  f("lambda", c.lambda);
  f("eta", c.eta);
}

const char* to_string(PosEncoding value) { return fields::name_of(value, kPosEncodings); }
const char* to_string(DecoderMask value) { return fields::name_of(value, kDecoderMasks); }
const char* to_string(LatentNorm value) { return fields::name_of(value, kLatentNorms); }
const char* to_string(DispersiveDistance value) { return fields::name_of(value, kDistances); }

PosEncoding parse_pos_encoding(const std::string& text) {
  return fields::parse_choice(text, kPosEncodings, "CAT config", "pos_encoding");
}
DecoderMask parse_decoder_mask(const std::string& text) {
  return fields::parse_choice(text, kDecoderMasks, "CAT config", "decoder_mask");
}
LatentNorm parse_latent_norm(const std::string& text) {
  return fields::parse_choice(text, kLatentNorms, "CAT config", "latent_norm");
}
DispersiveDistance parse_dispersive_distance(const std::string& text) {
  return fields::parse_choice(text, kDistances, "CAT config", "dispersive_distance");
}

namespace {

void check_at_least(const char* field, int64_t value, int64_t minimum) {
  TRAJCAT_CHECK(value >= minimum, "CAT config: {} must be >= {}, got {}", field, minimum, value);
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

Json CatConfig::to_json() const { return fields::to_json(*this); }

CatConfig CatConfig::from_json(const Json& json) {
  CatConfig c;
  fields::read_json(c, json, "CAT config");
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
