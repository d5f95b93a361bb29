#include "trajcat/policy/policy_config.h"
#include "trajcat/core/message_text.h"

#include <algorithm>
#include <cmath>

#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::policy {

using nlohmann::json;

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
  TRAJCAT_CHECK(representation == "cat" || representation == "raw" || representation == "codec",
                "policy: representation '{}' is not cat, raw or codec", representation);
  TRAJCAT_CHECK(!obs.empty(), "policy: no observation streams");
  for (const auto& s : obs) {
    TRAJCAT_CHECK(!s.name.empty() && s.dim >= 1, "policy: observation stream '{}' has dim {}",
                  s.name, s.dim);
  }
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

int64_t PolicyConfig::task_index(const std::string& task) const {
  if (task.empty() && tasks.size() == 1) return 0;
  auto it = std::find(tasks.begin(), tasks.end(), task);
  TRAJCAT_CHECK(it != tasks.end(), "policy was trained on tasks [{}], not '{}'",
                fmt::join(tasks, ", "), task);
  return it - tasks.begin();
}

json PolicyConfig::to_json() const {
  json streams = json::array();
  for (const auto& s : obs) streams.push_back({{"name", s.name}, {"dim", s.dim}});
  return {{"representation", representation},
          {"obs", streams},
          {"tasks", tasks},
          {"action_dim", action_dim},
          {"target_tokens", target_tokens},
          {"target_dim", target_dim},
          {"window_s", window_s},
          {"rates", rates},
          {"d_model", d_model},
          {"heads", heads},
          {"layers", layers},
          {"ffn_mult", ffn_mult},
          {"flow",
           {{"beta_alpha", flow.beta_alpha},
            {"beta_beta", flow.beta_beta},
            {"tau_min", flow.tau_min},
            {"sample_steps", flow.sample_steps}}}};
}

PolicyConfig PolicyConfig::from_json(const json& j) {
  PolicyConfig c;
  try {
    c.representation = j.at("representation").get<std::string>();
    for (const auto& s : j.at("obs")) {
      c.obs.push_back({s.at("name").get<std::string>(), s.at("dim").get<int64_t>()});
    }
    c.tasks = j.at("tasks").get<std::vector<std::string>>();
    c.action_dim = j.at("action_dim").get<int64_t>();
    c.target_tokens = j.at("target_tokens").get<int64_t>();
    c.target_dim = j.at("target_dim").get<int64_t>();
    c.window_s = j.at("window_s").get<double>();
    c.rates = j.at("rates").get<std::vector<double>>();
    c.d_model = j.at("d_model").get<int64_t>();
    c.heads = j.at("heads").get<int64_t>();
    c.layers = j.at("layers").get<int64_t>();
    c.ffn_mult = j.at("ffn_mult").get<int64_t>();
    const json& f = j.at("flow");
    c.flow.beta_alpha = f.at("beta_alpha").get<double>();
    c.flow.beta_beta = f.at("beta_beta").get<double>();
    c.flow.tau_min = f.at("tau_min").get<double>();
    c.flow.sample_steps = f.at("sample_steps").get<int64_t>();
  } catch (const json::exception& e) {
    fail("policy config: {}", describe_json_error(e));
  }
  c.validate();
  return c;
}

}  // namespace trajcat::policy
