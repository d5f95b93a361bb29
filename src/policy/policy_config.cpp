#include "trajcat/policy/policy_config.h"

#include <algorithm>
#include <cmath>

#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"

namespace trajcat::policy {

using nlohmann::json;

// The one list of each config's fields (core/field_list.h).
template <class Self, class Fields>
static fields::For<Self, ObsStream> visit_fields(Self& s, Fields& f) {
  f("name", s.name);
  f("dim", s.dim);
}

template <class Self, class Fields>
static fields::For<Self, CameraStream> visit_fields(Self& s, Fields& f) {
  f("name", s.name);
  f("height", s.height);
  f("width", s.width);
  f("channels", s.channels);
}

template <class Self, class Fields>
static fields::For<Self, FlowMatchingOptions> visit_fields(Self& o, Fields& f) {
  f("beta_alpha", o.beta_alpha);
  f("beta_beta", o.beta_beta);
  f("tau_min", o.tau_min);
  f("sample_steps", o.sample_steps);
}

template <class Self, class Fields>
static fields::For<Self, PolicyConfig> visit_fields(Self& c, Fields& f) {
  f("representation", c.representation);
  f("obs", c.obs);
  f("tasks", c.tasks);
  f("action_dim", c.action_dim);
  f("target_tokens", c.target_tokens);
  f("target_dim", c.target_dim);
  f("window_s", c.window_s);
  f("rates", c.rates);
  f("d_model", c.d_model);
  f("heads", c.heads);
  f("layers", c.layers);
  f("ffn_mult", c.ffn_mult);
  f("flow", c.flow);
  f("vocab_size", c.vocab_size);
  f("temperature", c.temperature);
  f("constrained_decoding", c.constrained_decoding);
  f("cameras", c.cameras);
  f("image_crop", c.image_crop);
  f("image_features", c.image_features);
}

PolicyConfig PolicyConfig::preset(const std::string& name) {
  PolicyConfig c;
  if (name == "base") return c;
  if (name == "small") {
    c.d_model = 64;
    c.heads = 4;
    c.layers = 3;
    return c;
  }
  if (name == "tiny") {
    c.d_model = 32;
    c.heads = 2;
    c.layers = 2;
    return c;
  }
  fail("unknown policy preset '{}'; expected tiny, small or base", name);
}

void PolicyConfig::validate() const {
  TRAJCAT_CHECK(representation == "cat" || representation == "raw" || representation == "codec" ||
                    autoregressive(),
                "policy: representation '{}' is not cat, raw, codec, fast or vq", representation);
  TRAJCAT_CHECK(!autoregressive() || (vocab_size >= 1 && target_dim == 1),
                "policy: a {} policy needs a vocabulary (got {}) and one id per token (got {})",
                representation, vocab_size, target_dim);
  TRAJCAT_CHECK(std::isfinite(temperature) && temperature >= 0,
                "policy: temperature {} must be finite and ≥ 0 (0 = greedy)", temperature);
  TRAJCAT_CHECK(!obs.empty(), "policy: no observation streams");
  for (const auto& s : obs) {
    TRAJCAT_CHECK(!s.name.empty() && s.dim >= 1, "policy: observation stream '{}' has dim {}",
                  s.name, s.dim);
  }
  for (const auto& camera : cameras) {
    TRAJCAT_CHECK(!camera.name.empty() && camera.height >= 1 && camera.width >= 1 &&
                      camera.channels >= 1 && camera.channels <= 4,
                  "policy: camera '{}' has frames {}×{}×{}", camera.name, camera.height,
                  camera.width, camera.channels);
    TRAJCAT_CHECK(image_crop >= 0 && image_crop <= std::min(camera.height, camera.width) &&
                      (image_crop > 0 || camera.height == camera.width),
                  "policy: image crop {} does not fit camera '{}' ({}×{}; 0 needs square frames)",
                  image_crop, camera.name, camera.height, camera.width);
    TRAJCAT_CHECK(crop_of(camera) >= 16, "policy: camera '{}' crop {} is below 16 pixels",
                  camera.name, crop_of(camera));
  }
  TRAJCAT_CHECK(cameras.empty() || (image_features >= 4 && image_features % 2 == 0),
                "policy: image_features {} must be even and ≥ 4", image_features);
  TRAJCAT_CHECK(!tasks.empty(), "policy: no task names");
  TRAJCAT_CHECK(action_dim >= 1, "policy: action_dim {} must be ≥ 1", action_dim);
  TRAJCAT_CHECK(target_tokens >= 1 && target_dim >= 1, "policy: target {}×{} is empty",
                target_tokens, target_dim);
  TRAJCAT_CHECK(std::isfinite(window_s) && window_s > 0, "policy: window {} s", window_s);
  TRAJCAT_CHECK(!rates.empty(), "policy: no training rates");
  for (double fs : rates) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "policy: impossible rate {} Hz", fs);
  }
  TRAJCAT_CHECK(d_model >= 2 && heads >= 1 && d_model % heads == 0,
                "policy: d_model {} is not divisible by heads {}", d_model, heads);
  TRAJCAT_CHECK(layers >= 1 && ffn_mult >= 1, "policy: layers {} / ffn_mult {} must be ≥ 1", layers,
                ffn_mult);
  flow.validate();
}

int64_t PolicyConfig::obs_dim() const {
  int64_t n = 0;
  for (const auto& s : obs) n += s.dim;
  return n;
}

int64_t PolicyConfig::crop_of(const CameraStream& camera) const {
  return image_crop > 0 ? image_crop : camera.height;
}

int64_t PolicyConfig::input_dim() const {
  int64_t n = obs_dim();
  for (const auto& camera : cameras) n += crop_of(camera) * crop_of(camera) * camera.channels;
  return n;
}

int64_t PolicyConfig::task_index(const std::string& task) const {
  if (task.empty() && tasks.size() == 1) return 0;
  auto it = std::find(tasks.begin(), tasks.end(), task);
  TRAJCAT_CHECK(it != tasks.end(), "policy was trained on tasks [{}], not '{}'",
                fmt::join(tasks, ", "), task);
  return it - tasks.begin();
}

json PolicyConfig::to_json() const { return fields::to_json(*this); }

PolicyConfig PolicyConfig::from_json(const json& j) {
  PolicyConfig c;
  // A policy checkpoint records every field: a missing one is a damaged file, not a default,
  // except the token-head and camera fields, which files from before them do not have.
  json with_head = j;
  if (with_head.is_object()) {
    if (!with_head.contains("vocab_size")) with_head["vocab_size"] = 0;
    if (!with_head.contains("temperature")) with_head["temperature"] = 0.0;
    if (!with_head.contains("constrained_decoding")) with_head["constrained_decoding"] = false;
    if (!with_head.contains("cameras")) with_head["cameras"] = json::array();  // before images
    if (!with_head.contains("image_crop")) with_head["image_crop"] = 0;
    if (!with_head.contains("image_features")) with_head["image_features"] = 32;
  }
  fields::read_json(c, with_head, "policy config", fields::UnknownKeys::kError,
                    fields::MissingKeys::kError);
  c.validate();
  return c;
}

}  // namespace trajcat::policy
