#include "trajcat/codec/cat_checkpoint.h"

#include <sstream>

#include <torch/optim/optimizer.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/archive.h"

namespace trajcat::codec {

void save_cat_checkpoint(const std::string& path, const CatConfig& config,
                         const data::Normalizer& normalizer, CatModel& model,
                         torch::optim::Optimizer* optimizer, const nlohmann::json& training,
                         const torch::nn::Module* training_model,
                         const data::RateUnits& rate_units) {
  CheckpointWriter writer;
  writer.put_json("format", {{"kind", "trajcat.cat"}, {"version", 1}});
  writer.put_json("config", config.to_json());
  writer.put_json("normalizer", normalizer.to_json());
  if (!rate_units.identity()) writer.put_json("rate_units", rate_units.to_json());
  writer.put_json("training", training);
  writer.put_blob("model", nn::archive_bytes(*model));
  if (optimizer) writer.put_blob("optimizer", nn::archive_bytes(*optimizer));
  if (training_model) writer.put_blob("training_model", nn::archive_bytes(*training_model));
  writer.write(path);
}

namespace {

/// The parameters of section `prefix` + `section` in a model built from `config`; a section
/// that does not match the config is a trajcat::Error naming the file and the section.
CatModel read_model(const CheckpointReader& reader, const std::string& prefix,
                    const std::string& section, const CatConfig& config) {
  CatModel model(config);
  try {
    torch::serialize::InputArchive archive;
    std::istringstream in(reader.blob(prefix + section));
    archive.load_from(in);
    model->load(archive);
  } catch (const c10::Error& e) {
    fail("checkpoint '{}': section '{}{}' does not match the config: {}", reader.path(), prefix,
         section, e.what_without_backtrace());
  }
  model->eval();
  return model;
}

}  // namespace

LoadedCat read_cat_checkpoint(const CheckpointReader& reader, const std::string& prefix) {
  const std::string& path = reader.path();
  for (const char* section : {"config", "normalizer", "model"}) {
    TRAJCAT_CHECK(reader.has(prefix + section), "checkpoint '{}': section '{}{}' is missing", path,
                  prefix, section);
  }
  LoadedCat loaded;
  try {
    loaded.config = CatConfig::from_json(reader.json(prefix + "config"));
    loaded.config.validate();
  } catch (const Error& e) {
    fail("checkpoint '{}': bad section '{}config': {}", path, prefix, e.what());
  }
  try {
    loaded.normalizer = data::Normalizer::from_json(reader.json(prefix + "normalizer"));
  } catch (const Error& e) {
    fail("checkpoint '{}': bad section '{}normalizer': {}", path, prefix, e.what());
  }
  TRAJCAT_CHECK(loaded.normalizer.dim() == loaded.config.action_dim,
                "checkpoint '{}': normalizer has {} dimensions, config action_dim {}", path,
                loaded.normalizer.dim(), loaded.config.action_dim);
  if (reader.has(prefix + "rate_units")) {
    try {
      loaded.rate_units = data::RateUnits::from_json(reader.json(prefix + "rate_units"));
    } catch (const Error& e) {
      fail("checkpoint '{}': bad section '{}rate_units': {}", path, prefix, e.what());
    }
    TRAJCAT_CHECK(loaded.rate_units.identity() ||
                      static_cast<int64_t>(loaded.rate_units.per_second_dims().size()) ==
                          loaded.config.action_dim,
                  "checkpoint '{}': rate units have {} dimensions, config action_dim {}", path,
                  loaded.rate_units.per_second_dims().size(), loaded.config.action_dim);
  }
  loaded.training =
      reader.has(prefix + "training") ? reader.json(prefix + "training") : nlohmann::json::object();
  loaded.model = read_model(reader, prefix, "model", loaded.config);
  for (const auto& p : loaded.model->parameters()) loaded.parameter_count += p.numel();
  if (reader.has(prefix + "optimizer")) loaded.optimizer_state = reader.blob(prefix + "optimizer");
  if (reader.has(prefix + "training_model")) {
    loaded.training_model = read_model(reader, prefix, "training_model", loaded.config);
  }
  return loaded;
}

LoadedCat load_cat_checkpoint(const std::string& path) {
  CheckpointReader reader = CheckpointReader::open(path);
  TRAJCAT_CHECK(reader.has("format") && reader.json("format").value("kind", "") == "trajcat.cat",
                "'{}' is a trajcat checkpoint but not a CAT tokenizer", path);
  return read_cat_checkpoint(reader);
}

}  // namespace trajcat::codec
