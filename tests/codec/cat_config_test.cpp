// CatConfig: JSON round trip, presets, refusal of bad values.
#include "trajcat/codec/cat_config.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

using Json = nlohmann::json;

CatConfig valid_config() {
  CatConfig c = CatConfig::preset("tiny");
  c.action_dim = 3;
  return c;
}

TEST(CatConfigTest, DefaultsFollowTheDesign) {
  CatConfig c;
  EXPECT_EQ(c.num_latents, 4);
  EXPECT_DOUBLE_EQ(c.lambda, 0.1);
  EXPECT_DOUBLE_EQ(c.eta, 1.0);
  EXPECT_DOUBLE_EQ(c.time_scale, 100.0);
  EXPECT_DOUBLE_EQ(c.rope_base, 10000.0);
  EXPECT_EQ(c.pos_encoding, PosEncoding::kFrope);
  EXPECT_EQ(c.decoder_mask, DecoderMask::kCausal);
  EXPECT_EQ(c.latent_norm, LatentNorm::kRms);
  EXPECT_EQ(c.dispersive_distance, DispersiveDistance::kCosine);
  EXPECT_TRUE(c.freq_conditioning);
  EXPECT_TRUE(c.query_time_embedding);
  EXPECT_DOUBLE_EQ(c.latent_span_s, 0.0);  // the paper's unanchored registers; the trainer anchors
  c.action_dim = 7;
  EXPECT_EQ(c.resolved_latent_dim(), 7);
  c.latent_dim = 5;
  EXPECT_EQ(c.resolved_latent_dim(), 5);
}

TEST(CatConfigTest, JsonRoundTripKeepsEveryField) {
  CatConfig c = valid_config();
  c.num_latents = 6;
  c.latent_dim = 5;
  c.ffn_mult = 2;
  c.pos_encoding = PosEncoding::kLearned;
  c.time_scale = 50;
  c.rope_base = 500;
  c.max_length = 64;
  c.decoder_mask = DecoderMask::kFull;
  c.freq_conditioning = false;
  c.query_time_embedding = false;
  c.latent_norm = LatentNorm::kNone;
  c.dispersive_distance = DispersiveDistance::kCosine;
  c.lambda = 0.25;
  c.eta = 0.5;
  c.latent_span_s = 1.5;
  const Json j = c.to_json();
  const CatConfig back = CatConfig::from_json(Json::parse(j.dump()));
  EXPECT_EQ(back.to_json(), j);
  EXPECT_EQ(j.at("pos_encoding"), "learned");
  EXPECT_EQ(j.at("decoder_mask"), "full");
  EXPECT_EQ(j.at("freq_conditioning"), false);
  EXPECT_EQ(back.num_latents, 6);
  EXPECT_EQ(back.max_length, 64);
  EXPECT_DOUBLE_EQ(back.eta, 0.5);
  EXPECT_DOUBLE_EQ(back.latent_span_s, 1.5);
  // A checkpoint written before the field existed loads unanchored.
  Json old = j;
  old.erase("latent_span_s");
  EXPECT_DOUBLE_EQ(CatConfig::from_json(old).latent_span_s, 0.0);
}

TEST(CatConfigTest, FromJsonOverridesDefaultsAndAcceptsOnOff) {
  CatConfig c = CatConfig::from_json(
      Json{{"num_latents", 8}, {"freq_conditioning", "off"}, {"query_time_embedding", "on"}});
  EXPECT_EQ(c.num_latents, 8);
  EXPECT_FALSE(c.freq_conditioning);
  EXPECT_TRUE(c.query_time_embedding);
  EXPECT_EQ(c.d_model, CatConfig().d_model);
  EXPECT_EQ(c.action_dim, 0);  // unset is fine until the model is built
  EXPECT_THROW(c.validate(), Error);
}

TEST(CatConfigTest, PresetsHaveThePublishedSizes) {
  CatConfig tiny = CatConfig::preset("tiny");
  EXPECT_EQ(tiny.d_model, 32);
  EXPECT_EQ(tiny.encoder_layers, 1);
  EXPECT_EQ(tiny.decoder_layers, 1);
  EXPECT_EQ(tiny.heads, 2);
  CatConfig small = CatConfig::preset("small");
  EXPECT_EQ(small.d_model, 128);
  EXPECT_EQ(small.encoder_layers, 4);
  EXPECT_EQ(small.heads, 4);
  CatConfig paper = CatConfig::preset("paper");
  EXPECT_EQ(paper.d_model, 512);
  EXPECT_EQ(paper.encoder_layers, 8);
  EXPECT_EQ(paper.decoder_layers, 8);
  EXPECT_EQ(paper.heads, 8);
  EXPECT_EQ(paper.ffn_mult, 4);
  EXPECT_THROW(CatConfig::preset("huge"), Error);
}

void expect_invalid(const std::function<void(CatConfig&)>& change, const std::string& needle) {
  CatConfig c = valid_config();
  change(c);
  try {
    c.validate();
    ADD_FAILURE() << "expected trajcat::Error mentioning " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CatConfigTest, BadValuesAreRefusedWithTheFieldNamed) {
  valid_config().validate();
  expect_invalid([](CatConfig& c) { c.num_latents = 0; }, "num_latents");
  expect_invalid([](CatConfig& c) { c.action_dim = 0; }, "action_dim");
  expect_invalid([](CatConfig& c) { c.heads = 3; }, "divisible by heads");
  expect_invalid([](CatConfig& c) { c.heads = 32; }, "even");  // head dim 1
  expect_invalid([](CatConfig& c) { c.encoder_layers = 0; }, "encoder_layers");
  expect_invalid([](CatConfig& c) { c.decoder_layers = -1; }, "decoder_layers");
  expect_invalid([](CatConfig& c) { c.latent_dim = -2; }, "latent_dim");
  expect_invalid([](CatConfig& c) { c.time_scale = 0; }, "time_scale");
  expect_invalid([](CatConfig& c) { c.latent_span_s = -1; }, "latent_span_s");
  expect_invalid([](CatConfig& c) { c.rope_base = 1; }, "rope_base");
  expect_invalid([](CatConfig& c) { c.max_length = 0; }, "max_length");
  expect_invalid([](CatConfig& c) { c.lambda = -0.1; }, "lambda");
  expect_invalid([](CatConfig& c) { c.eta = 0; }, "eta");
}

TEST(CatConfigTest, UnnormalizedLatentsWithL2DispersionAreRefused) {
  expect_invalid(
      [](CatConfig& c) {
        c.latent_norm = LatentNorm::kNone;
        c.dispersive_distance = DispersiveDistance::kL2;
      },
      "unbounded below");
  CatConfig c = valid_config();
  c.latent_norm = LatentNorm::kNone;
  c.dispersive_distance = DispersiveDistance::kL2;
  c.lambda = 0;
  EXPECT_NO_THROW(c.validate());  // no regularizer, nothing to blow up
  c.lambda = 0.1;
  c.dispersive_distance = DispersiveDistance::kCosine;
  EXPECT_NO_THROW(c.validate());  // cosine is scale-free
  c.latent_norm = LatentNorm::kRms;
  c.dispersive_distance = DispersiveDistance::kL2;
  EXPECT_NO_THROW(c.validate());  // unit-RMS latents bound the distance
}

TEST(CatConfigTest, BadJsonIsRefused) {
  EXPECT_THROW(CatConfig::from_json(Json::array()), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"num_latent", 4}}), Error);  // typo
  EXPECT_THROW(CatConfig::from_json(Json{{"num_latents", "4"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"num_latents", 2.5}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"lambda", "big"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"pos_encoding", "rope"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"decoder_mask", "triangular"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"latent_norm", "layer"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"dispersive_distance", "l1"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"freq_conditioning", "yes"}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"num_latents", 0}}), Error);
  EXPECT_THROW(CatConfig::from_json(Json{{"latent_norm", "none"}, {"dispersive_distance", "l2"}}),
               Error);
}

}  // namespace
}  // namespace trajcat::codec
