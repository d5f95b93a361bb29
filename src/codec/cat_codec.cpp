#include "trajcat/codec/cat_codec.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <ATen/ATen.h>
#include <fmt/ranges.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include "codec/codec_factories.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"
#include "trajcat/core/message_text.h"

namespace trajcat::codec {
namespace {

using nlohmann::json;

constexpr int64_t kDefaultSteps = 2000;
constexpr int64_t kDefaultBatch = 32;

/// The CatConfig overrides of the options, in the order they apply after the preset.
json config_overrides(const CatCodecOptions& o) {
  json overrides = {{"latent_norm", "none"}, {"num_latents", o.num_latents}};
  for (const auto& [key, value] : o.config.items()) overrides[key] = value;
  return overrides;
}

/// A directory under the system temp dir, removed with everything in it when this dies.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "trajcat-cat-XXXXXX").string();
    TRAJCAT_CHECK(::mkdtemp(pattern.data()) != nullptr,
                  "cat fit: cannot create a temporary directory '{}'", pattern);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string model_bytes(CatModel& model) {
  torch::serialize::OutputArchive archive;
  model->save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

/// Options of a plain tokenizer checkpoint at `path`: its exact config, and the recipe its
/// training options record (defaults for fields it does not record). A recorded field of the
/// wrong type or an unknown preset is an error naming the checkpoint and the field: refitting
/// with a recipe the file does not hold would silently train something else.
CatCodecOptions options_of_plain(const LoadedCat& loaded, const std::string& path) {
  CatCodecOptions o;
  const json training_options = loaded.training.is_object()
                                    ? loaded.training.value("options", json::object())
                                    : json::object();
  TRAJCAT_CHECK(training_options.is_object(),
                "checkpoint '{}': section 'training' records options that are not an object", path);
  // The recorded training options share their names with the codec options they set (preset,
  // lr, lr_min, warmup, weight_decay, augment_shift, delta_units); the other training options
  // are not the codec's. A run that records no delta_units was made in "step".
  o.delta_units = "step";
  fields::read_json(o, training_options,
                    fmt::format("checkpoint '{}': recorded training options", printable(path)),
                    fields::UnknownKeys::kIgnore);
  o.num_latents = loaded.config.num_latents;
  o.config = loaded.config.to_json();
  o.config.erase("action_dim");
  try {
    o.validate();
  } catch (const Error& e) {
    fail("checkpoint '{}': its recorded training recipe is not valid: {}", path, e.what());
  }
  return o;
}

LatentRefineOptions refinement(const CatCodecOptions& o) {
  LatentRefineOptions r;
  r.steps = o.refine_steps;
  r.lr = o.refine_lr;
  return r;
}

at::Tensor code_tensor(const Code& code, int64_t K, int64_t Dz) {
  TRAJCAT_CHECK(code.tokens.empty(), "cat decode: expected continuous values, got {} tokens",
                code.tokens.size());
  TRAJCAT_CHECK(static_cast<int64_t>(code.values.size()) == K * Dz,
                "cat decode: expected {} x {} = {} values, got {}", K, Dz, K * Dz,
                code.values.size());
  TRAJCAT_CHECK(code.shape.empty() || code.shape == std::vector<int64_t>({K, Dz}),
                "cat decode: expected shape [{}, {}], got [{}]", K, Dz,
                fmt::join(code.shape, ", "));
  for (size_t i = 0; i < code.values.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(code.values[i]), "cat decode: value {} is {}", i, code.values[i]);
  }
  return at::from_blob(const_cast<float*>(code.values.data()), {K, Dz}, at::kFloat).clone();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options.

/// The one list of CatCodecOptions' fields (core/field_list.h).
template <class Self, class Fields>
static fields::For<Self, CatCodecOptions> visit_fields(Self& o, Fields& f) {
  f("preset", o.preset);
  f("num_latents", o.num_latents);
  f("config", o.config);
  f("lr", o.lr);
  f("lr_min", o.lr_min);
  f("warmup", o.warmup);
  f("weight_decay", o.weight_decay);
  f("augment_shift", o.augment_shift);
  f("delta_units", o.delta_units);
  f("refine_steps", o.refine_steps);
  f("refine_lr", o.refine_lr);
}

CatConfig CatCodecOptions::resolved_config(int64_t action_dim) const {
  TRAJCAT_CHECK(config.is_object(), "cat option 'config': expected a JSON object, got {}",
                config.dump());
  json merged = CatConfig::preset(preset).to_json();
  const json overrides = config_overrides(*this);
  for (const auto& [key, value] : overrides.items()) merged[key] = value;
  merged["action_dim"] = action_dim;
  CatConfig c = CatConfig::from_json(merged);
  c.validate(/*require_action_dim=*/action_dim > 0);
  return c;
}

void CatCodecOptions::validate() const {
  TRAJCAT_CHECK(num_latents >= 1, "cat option 'num_latents' must be >= 1, got {}", num_latents);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0, "cat option 'lr' must be positive, got {}", lr);
  TRAJCAT_CHECK(std::isfinite(lr_min) && lr_min >= 0 && lr_min <= lr,
                "cat option 'lr_min' must be in [0, lr = {}], got {}", lr, lr_min);
  TRAJCAT_CHECK(warmup >= 0, "cat option 'warmup' must be >= 0, got {}", warmup);
  TRAJCAT_CHECK(std::isfinite(weight_decay) && weight_decay >= 0,
                "cat option 'weight_decay' must be >= 0, got {}", weight_decay);
  TRAJCAT_CHECK(std::isfinite(augment_shift) && augment_shift >= 0,
                "cat option 'augment_shift' must be >= 0, got {}", augment_shift);
  TRAJCAT_CHECK(delta_units == "second" || delta_units == "step",
                "cat option 'delta_units' must be 'second' or 'step', got '{}'", delta_units);
  TRAJCAT_CHECK(refine_steps >= 0, "cat option 'refine_steps' must be >= 0, got {}", refine_steps);
  TRAJCAT_CHECK(std::isfinite(refine_lr) && refine_lr > 0,
                "cat option 'refine_lr' must be positive, got {}", refine_lr);
  try {
    resolved_config();
  } catch (const Error& e) {
    fail("cat options: {}", e.what());
  }
}

json CatCodecOptions::to_json() const { return fields::to_json(*this); }

CatCodecOptions CatCodecOptions::from_json(const json& j) {
  CatCodecOptions o;
  if (j.is_null()) return o;
  fields::read_json(o, j, "cat options");
  o.validate();
  return o;
}

// ---------------------------------------------------------------------------------------------
// Codec.

CatCodec::CatCodec(CatCodecOptions options) : options_(std::move(options)) { options_.validate(); }

CatCodec::CatCodec(CatCodecOptions options, CatTokenizer tokenizer)
    : options_(std::move(options)),
      tokenizer_(std::make_unique<CatTokenizer>(std::move(tokenizer))) {
  tokenizer_->set_refinement(refinement(options_));
}

CatCodec::~CatCodec() = default;

const CatTokenizer& CatCodec::tokenizer() const {
  TRAJCAT_CHECK(tokenizer_, "cat: the codec is not fitted (call fit() or load one)");
  return *tokenizer_;
}

std::string CatCodec::label() const {
  const int64_t K = tokenizer_ ? tokenizer_->num_latents() : options_.resolved_config().num_latents;
  return options_.refine_steps > 0 ? fmt::format("cat K={} refine={}", K, options_.refine_steps)
                                   : fmt::format("cat K={}", K);
}

void CatCodec::set_inference_options(const json& options) {
  TRAJCAT_CHECK(options.is_object(), "cat: inference options must be a JSON object, got {}",
                options.dump());
  json merged = options_.to_json();
  for (const auto& [key, value] : options.items()) {
    TRAJCAT_CHECK(key == "refine_steps" || key == "refine_lr",
                  "cat: '{}' cannot be set on a fitted codec (inference options: refine_steps, "
                  "refine_lr)",
                  key);
    merged[key] = value;
  }
  CatCodecOptions changed = CatCodecOptions::from_json(merged);  // validates
  if (tokenizer_) tokenizer_->set_refinement(refinement(changed));
  options_ = std::move(changed);
}

int64_t CatCodec::action_dim() const { return tokenizer_ ? tokenizer_->action_dim() : 0; }

double CatCodec::code_size(double, int64_t) const {
  if (tokenizer_) return static_cast<double>(tokenizer_->num_latents() * tokenizer_->latent_dim());
  CatConfig c = options_.resolved_config();
  TRAJCAT_CHECK(c.latent_dim > 0,
                "cat code_size: the latent size is the action dimension, known after fit()");
  return static_cast<double>(c.num_latents * c.latent_dim);
}

void CatCodec::fit(data::ChunkSampler& chunks, const FitOptions& fit_options) {
  CatTrainOptions o;
  o.preset = options_.preset;
  o.config_overrides = config_overrides(options_);
  o.window_s = chunks.spec().window_s;
  o.chunk = chunks.spec().chunk_size.value_or(0);
  o.steps = fit_options.steps > 0 ? fit_options.steps : kDefaultSteps;
  o.batch = fit_options.batch > 0 ? fit_options.batch : kDefaultBatch;
  o.lr = options_.lr;
  o.lr_min = options_.lr_min;
  o.warmup = std::min(options_.warmup, o.steps / 5);
  o.weight_decay = options_.weight_decay;
  o.augment_shift = options_.augment_shift;
  o.delta_units = options_.delta_units;
  o.seed = fit_options.seed;
  o.threads = fit_options.threads;
  o.quiet = fit_options.quiet;
  o.checkpoint_every = std::min<int64_t>(500, o.steps);
  o.val_every = o.steps;

  std::unique_ptr<TempDir> temp;
  std::string dir = fit_options.work_dir;
  if (dir.empty()) {
    temp = std::make_unique<TempDir>();
    dir = temp->path();
  } else {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    TRAJCAT_CHECK(!error, "cat fit: cannot create work directory '{}': {}", dir, error.message());
  }
  o.out = (std::filesystem::path(dir) / "cat.ckpt").string();
  train_cat(o, chunks.dataset());
  tokenizer_ = std::make_unique<CatTokenizer>(CatTokenizer::load(o.out));
  tokenizer_->set_refinement(refinement(options_));
}

Code CatCodec::encode(const data::Array2f& chunk, double fs) const {
  const CatTokenizer& cat = tokenizer();
  TRAJCAT_CHECK(static_cast<int64_t>(chunk.values.size()) == chunk.rows * chunk.cols,
                "cat encode: chunk holds {} values, expected {} x {}", chunk.values.size(),
                chunk.rows, chunk.cols);
  for (size_t i = 0; i < chunk.values.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(chunk.values[i]), "cat encode: value at step {} dim {} is {}",
                  static_cast<int64_t>(i) / chunk.cols, static_cast<int64_t>(i) % chunk.cols,
                  chunk.values[i]);
  }
  at::Tensor z = cat.encode(chunk, fs).to(at::kFloat).contiguous();  // [K, D_z]
  Code code;
  code.values.assign(z.data_ptr<float>(), z.data_ptr<float>() + z.numel());
  code.shape = {z.size(0), z.size(1)};
  return code;
}

data::Array2f CatCodec::decode(const Code& code, double fs, int64_t n) const {
  const CatTokenizer& cat = tokenizer();
  return cat.decode(code_tensor(code, cat.num_latents(), cat.latent_dim()), fs, n);
}

void CatCodec::save_state(CheckpointWriter& writer) const {
  TRAJCAT_CHECK(tokenizer_, "cat save: the codec is not fitted (call fit() first)");
  writer.put_json("cat.options", options_.to_json());
  writer.put_json("cat.config", tokenizer_->config().to_json());
  writer.put_json("cat.normalizer", tokenizer_->normalizer().to_json());
  if (!tokenizer_->rate_units().identity()) {
    writer.put_json("cat.rate_units", tokenizer_->rate_units().to_json());
  }
  writer.put_json("cat.training", tokenizer_->training());
  writer.put_blob("cat.model", model_bytes(tokenizer_->model()));
}

std::unique_ptr<CatCodec> CatCodec::from_checkpoint(const CheckpointReader& reader) {
  const std::string& path = reader.path();
  bool plain = false;
  if (reader.has("format")) {
    try {
      const json& format = reader.json("format");
      plain = format.is_object() && format.value("kind", "") == "trajcat.cat";
    } catch (const Error&) {
      plain = false;  // a blob named "format": not a tokenizer checkpoint
    }
  }
  if (!plain) {
    TRAJCAT_CHECK(reader.has("cat.config"),
                  "'{}' holds neither a CAT codec nor a CAT tokenizer checkpoint", path);
  }
  LoadedCat loaded = read_cat_checkpoint(reader, plain ? "" : "cat.");
  CatCodecOptions options;
  if (plain || !reader.has("cat.options")) {
    options = options_of_plain(loaded, path);
  } else {
    try {
      json recorded = reader.json("cat.options");
      // Codec files written before the option existed were fitted in per-step units.
      if (recorded.is_object() && !recorded.contains("delta_units"))
        recorded["delta_units"] = "step";
      options = CatCodecOptions::from_json(recorded);
    } catch (const Error& e) {
      fail("checkpoint '{}': bad section 'cat.options': {}", path, e.what());
    }
  }
  return std::make_unique<CatCodec>(std::move(options), CatTokenizer(std::move(loaded), path));
}

// ---------------------------------------------------------------------------------------------
// Registry hooks (codec_factories.h).

std::unique_ptr<ActionCodec> make_cat_codec(const nlohmann::json& options) {
  return std::make_unique<CatCodec>(CatCodecOptions::from_json(options));
}

std::unique_ptr<ActionCodec> load_cat_codec(const CheckpointReader& reader) {
  return CatCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
