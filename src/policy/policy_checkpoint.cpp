#include "trajcat/policy/policy_checkpoint.h"

#include <sstream>

#include <torch/optim/optimizer.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/archive.h"

namespace trajcat::policy {

void save_policy_checkpoint(const std::string& path, const PolicyConfig& config,
                            const data::Normalizer& obs_normalizer,
                            const TargetRepresentation& representation, PolicyNet& model,
                            torch::optim::Optimizer* optimizer, const nlohmann::json& training) {
  CheckpointWriter writer;
  writer.put_json("format", {{"kind", "trajcat.policy"}, {"version", 1}});
  writer.put_json("config", config.to_json());
  writer.put_json("obs_normalizer", obs_normalizer.to_json());
  representation.save(writer);
  writer.put_json("training", training);
  writer.put_blob("model", nn::archive_bytes(*model));
  if (optimizer) writer.put_blob("optimizer", nn::archive_bytes(*optimizer));
  writer.write(path);
}

LoadedPolicy load_policy_checkpoint(const std::string& path) {
  CheckpointReader reader = CheckpointReader::open(path);
  TRAJCAT_CHECK(
      reader.has("format") && reader.json("format").value("kind", "") == "trajcat.policy",
      "'{}' is a trajcat checkpoint but not a policy (kind '{}')", path,
      reader.has("format") ? reader.json("format").value("kind", "") : std::string("none"));
  LoadedPolicy loaded;
  try {
    loaded.config = PolicyConfig::from_json(reader.json("config"));
    loaded.obs_normalizer = data::Normalizer::from_json(reader.json("obs_normalizer"));
  } catch (const Error& e) {
    fail("policy checkpoint '{}': {}", path, e.what());
  }
  TRAJCAT_CHECK(loaded.obs_normalizer.dim() == loaded.config.obs_dim(),
                "policy checkpoint '{}': observation normalizer has {} dims, config {}", path,
                loaded.obs_normalizer.dim(), loaded.config.obs_dim());
  loaded.representation = load_representation(reader);
  TRAJCAT_CHECK(loaded.representation->name() == loaded.config.representation &&
                    loaded.representation->token_dim() == loaded.config.target_dim,
                "policy checkpoint '{}': representation does not match the config", path);
  loaded.training = reader.has("training") ? reader.json("training") : nlohmann::json::object();
  loaded.model = PolicyNet(loaded.config);
  auto archive = nn::read_archive(reader.blob("model"), path, "model");
  try {
    loaded.model->load(archive);
  } catch (const c10::Error& e) {
    fail("policy checkpoint '{}': parameters do not match the config: {}", path,
         e.what_without_backtrace());
  }
  loaded.model->eval();
  if (reader.has("optimizer")) loaded.optimizer_state = reader.blob("optimizer");
  return loaded;
}

}  // namespace trajcat::policy
