#include "trajcat/codec/vq_codec.h"
#include "trajcat/core/message_text.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <torch/optim/adamw.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>

#include "codec/codec_factories.h"
#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_trainer.h"
#include "trajcat/codec/chunk_tensors.h"
#include "trajcat/codec/vq_model.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"
#include "trajcat/core/progress.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/trainer_scaffold.h"

namespace trajcat::codec {
namespace {

using nlohmann::json;

constexpr int64_t kDefaultSteps = 2000;
constexpr int64_t kDefaultBatch = 64;
constexpr double kGradClip = 1.0;
/// Vectors the codebook initialization sees per codeword (k-means on C · this many vectors).
constexpr int64_t kInitVectorsPerCode = 4;

at::Tensor check_rate(double fs, const char* where) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "vq {}: rate must be a positive number of Hz, got {}",
                where, fs);
  return at::full({1}, fs, at::kFloat);
}

}  // namespace

struct VqCodec::State {
  data::Normalizer normalizer;
  VqModel model{nullptr};
  json training;
};

// ---------------------------------------------------------------------------------------------
// Options.

void VqCodecOptions::validate() const {
  TRAJCAT_CHECK(tokens >= 1, "vq option 'tokens' must be >= 1, got {}", tokens);
  TRAJCAT_CHECK(quantizers >= 1, "vq option 'quantizers' must be >= 1, got {}", quantizers);
  TRAJCAT_CHECK(codebook_size >= 2 && codebook_size <= (int64_t{1} << 30),
                "vq option 'codebook_size' must be in [2, 2^30], got {}", codebook_size);
  TRAJCAT_CHECK(dim >= 1, "vq option 'dim' must be >= 1, got {}", dim);
  TRAJCAT_CHECK(d_model >= 2 && heads >= 1 && d_model % heads == 0 && (d_model / heads) % 2 == 0,
                "vq options 'd_model' {} / 'heads' {}: d_model must be divisible by heads with an "
                "even head dimension",
                d_model, heads);
  TRAJCAT_CHECK(layers >= 1, "vq option 'layers' must be >= 1, got {}", layers);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0, "vq option 'lr' must be positive, got {}", lr);
  TRAJCAT_CHECK(std::isfinite(lr_min) && lr_min >= 0 && lr_min <= lr,
                "vq option 'lr_min' must be in [0, lr = {}], got {}", lr, lr_min);
  TRAJCAT_CHECK(warmup >= 0, "vq option 'warmup' must be >= 0, got {}", warmup);
  TRAJCAT_CHECK(std::isfinite(weight_decay) && weight_decay >= 0,
                "vq option 'weight_decay' must be >= 0, got {}", weight_decay);
  TRAJCAT_CHECK(std::isfinite(beta) && beta >= 0, "vq option 'beta' must be >= 0, got {}", beta);
  TRAJCAT_CHECK(decay > 0 && decay < 1, "vq option 'decay' must be in (0, 1), got {}", decay);
}

/// The one list of VqCodecOptions' fields (core/field_list.h).
template <class Self, class Fields>
static fields::For<Self, VqCodecOptions> visit_fields(Self& o, Fields& f) {
  f("tokens", o.tokens);
  f("quantizers", o.quantizers);
  f("codebook_size", o.codebook_size);
  f("dim", o.dim);
  f("d_model", o.d_model);
  f("heads", o.heads);
  f("layers", o.layers);
  f("lr", o.lr);
  f("lr_min", o.lr_min);
  f("warmup", o.warmup);
  f("weight_decay", o.weight_decay);
  f("beta", o.beta);
  f("decay", o.decay);
}

json VqCodecOptions::to_json() const { return fields::to_json(*this); }

VqCodecOptions VqCodecOptions::from_json(const json& j) {
  VqCodecOptions o;
  if (j.is_null()) return o;
  fields::read_json(o, j, "vq options");
  o.validate();
  return o;
}

// ---------------------------------------------------------------------------------------------
// Codec.

namespace {

VqModelOptions model_options(const VqCodecOptions& o, int64_t action_dim) {
  return VqModelOptions(action_dim)
      .tokens(o.tokens)
      .dim(o.dim)
      .quantizers(o.quantizers)
      .codebook_size(o.codebook_size)
      .d_model(o.d_model)
      .heads(o.heads)
      .layers(o.layers)
      .decay(o.decay);
}

std::string model_bytes(VqModel& model) {
  torch::serialize::OutputArchive archive;
  model->save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

}  // namespace

VqCodec::VqCodec(VqCodecOptions options) : options_(std::move(options)) { options_.validate(); }

VqCodec::~VqCodec() = default;

std::string VqCodec::label() const {
  return fmt::format("vq L={} Q={}x{}", options_.tokens, options_.quantizers,
                     options_.codebook_size);
}

bool VqCodec::fitted() const { return state_ != nullptr; }

int64_t VqCodec::action_dim() const { return state_ ? state_->normalizer.dim() : 0; }

const json& VqCodec::training() const {
  static const json kNull;
  return state_ ? state_->training : kNull;
}

namespace {

/// Codebooks from data: k-means on the (untrained) encoder's outputs of a first sample of at
/// least `batch` chunks and kInitVectorsPerCode vectors per code.
void initialize_codebooks(VqModel& model, data::ChunkSampler& chunks,
                          const data::Normalizer& normalizer, const VqCodecOptions& options,
                          int64_t batch) {
  const int64_t init_chunks = std::max<int64_t>(
      batch, (options.codebook_size * kInitVectorsPerCode + options.tokens - 1) / options.tokens);
  ChunkTensors init = to_tensors(chunks.sample_batch(init_chunks), normalizer);
  model->initialize(init.actions, init.fs, init.mask);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void VqCodec::fit(data::ChunkSampler& chunks, const FitOptions& fit_options) {
  const auto wall_start = std::chrono::steady_clock::now();
  const int64_t steps = fit_options.steps > 0 ? fit_options.steps : kDefaultSteps;
  const int64_t batch = fit_options.batch > 0 ? fit_options.batch : kDefaultBatch;
  TRAJCAT_CHECK(fit_options.threads >= 0, "vq fit: threads must be >= 0, got {}",
                fit_options.threads);
  nn::set_training_threads(fit_options.threads);

  const data::Dataset& dataset = chunks.dataset();
  auto state = std::make_unique<State>();
  state->normalizer = data::Normalizer::fit(dataset);
  const int64_t D = state->normalizer.dim();
  torch::manual_seed(fit_options.seed);
  state->model = VqModel(model_options(options_, D));
  VqModel& model = state->model;
  torch::optim::AdamW optimizer(
      model->parameters(),
      torch::optim::AdamWOptions(options_.lr).weight_decay(options_.weight_decay));

  // The schedule is CAT's (warmup, cosine to lr_min).
  CatTrainOptions schedule;
  schedule.lr = options_.lr;
  schedule.lr_min = options_.lr_min;
  schedule.steps = steps;
  schedule.warmup = std::min(options_.warmup, steps / 5);

  model->train();
  initialize_codebooks(model, chunks, state->normalizer, options_, batch);

  ProgressLine progress("fit vq", steps, 2.0);
  double rec_value = 0.0, commit_value = 0.0;
  for (int64_t step = 0; step < steps; ++step) {
    const double lr = cat_learning_rate(schedule, step);
    nn::set_learning_rate(optimizer, lr);
    ChunkTensors b = to_tensors(chunks.sample_batch(batch), state->normalizer);
    VqOutput out = model->forward(b.actions, b.fs, b.mask);
    at::Tensor rec = reconstruction_loss(out.reconstruction, b.actions, b.mask);
    at::Tensor loss = rec + options_.beta * out.commitment;
    optimizer.zero_grad();
    loss.backward();
    nn::clip_and_step(optimizer, kGradClip);

    rec_value = rec.item<double>();
    commit_value = out.commitment.item<double>();
    TRAJCAT_CHECK(std::isfinite(rec_value) && std::isfinite(commit_value),
                  "vq fit diverged at step {}: reconstruction {}, commitment {}", step + 1,
                  rec_value, commit_value);
    if (!fit_options.quiet) {
      progress.update(step + 1, {{"rec", rec_value},
                                 {"commit", commit_value},
                                 {"ppl0", model->rvq()->perplexity(0)},
                                 {"lr", lr}});
    }
  }
  if (!fit_options.quiet) progress.finish();
  model->eval();

  json perplexity = json::array();
  for (int64_t q = 0; q < options_.quantizers; ++q) {
    perplexity.push_back(model->rvq()->perplexity(q));
  }
  state->training = {{"steps", steps},
                     {"batch", batch},
                     {"seed", fit_options.seed},
                     {"final_rec", rec_value},
                     {"final_commitment", commit_value},
                     {"perplexity", perplexity},
                     {"train_episodes", dataset.episodes.size()},
                     {"train_frames", dataset.num_frames()},
                     {"rates", dataset.rates()},
                     {"wall_s", seconds_since(wall_start)}};
  state_ = std::move(state);
}

Code VqCodec::encode(const data::Array2f& chunk, double fs) const {
  TRAJCAT_CHECK(state_, "vq encode: the codec is not fitted (call fit() or load one)");
  at::Tensor rate = check_rate(fs, "encode");
  const int64_t D = action_dim();
  TRAJCAT_CHECK(chunk.rows >= 1, "vq encode: the chunk has no steps");
  TRAJCAT_CHECK(chunk.cols == D,
                "vq encode: chunk has {} action dimensions, the codec was fitted "
                "on {}",
                chunk.cols, D);
  TRAJCAT_CHECK(static_cast<int64_t>(chunk.values.size()) == chunk.rows * chunk.cols,
                "vq encode: chunk holds {} values, expected {} x {}", chunk.values.size(),
                chunk.rows, chunk.cols);
  for (size_t i = 0; i < chunk.values.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(chunk.values[i]), "vq encode: value at step {} dim {} is {}",
                  static_cast<int64_t>(i) / D, static_cast<int64_t>(i) % D, chunk.values[i]);
  }
  data::Array2f normalized = chunk;
  state_->normalizer.normalize(normalized);
  at::Tensor actions =
      at::from_blob(normalized.values.data(), {1, chunk.rows, D}, at::kFloat).clone();
  at::Tensor codes = state_->model->encode(actions, rate).to(at::kInt).contiguous();  // [1, Q, L]
  Code code;
  code.tokens.assign(codes.data_ptr<int32_t>(), codes.data_ptr<int32_t>() + codes.numel());
  code.shape = {options_.quantizers, options_.tokens};
  return code;
}

data::Array2f VqCodec::decode(const Code& code, double fs, int64_t n) const {
  TRAJCAT_CHECK(state_, "vq decode: the codec is not fitted (call fit() or load one)");
  TRAJCAT_CHECK(code.values.empty(),
                "vq decode: expected discrete tokens, got a continuous code of {} values",
                code.values.size());
  at::Tensor rate = check_rate(fs, "decode");
  TRAJCAT_CHECK(n >= 1, "vq decode: n must be >= 1, got {}", n);
  const int64_t Q = options_.quantizers, L = options_.tokens, C = options_.codebook_size;
  // Row-major {Q, L}; clamp ids, leave missing entries out (-1), ignore extra ones.
  at::Tensor codes = at::full({1, Q, L}, -1, at::kLong);
  auto view = codes.accessor<int64_t, 3>();
  const int64_t count = std::min<int64_t>(static_cast<int64_t>(code.tokens.size()), Q * L);
  for (int64_t i = 0; i < count; ++i) {
    view[0][i / L][i % L] = std::clamp<int64_t>(code.tokens[static_cast<size_t>(i)], 0, C - 1);
  }
  at::Tensor out = state_->model->decode(codes, rate, n).squeeze(0).contiguous();  // [n, D]
  data::Array2f actions(n, action_dim());
  std::copy(out.data_ptr<float>(), out.data_ptr<float>() + out.numel(), actions.values.begin());
  state_->normalizer.denormalize(actions);
  return actions;
}

bool VqCodec::well_formed(const Code& code, double fs, int64_t n) const {
  TRAJCAT_CHECK(state_, "vq well_formed: the codec is not fitted (call fit() or load one)");
  check_rate(fs, "decode");
  TRAJCAT_CHECK(n >= 1, "vq decode: n must be >= 1, got {}", n);
  if (!code.values.empty()) return false;
  if (static_cast<int64_t>(code.tokens.size()) != options_.quantizers * options_.tokens) {
    return false;
  }
  for (int32_t t : code.tokens) {
    if (t < 0 || t >= options_.codebook_size) return false;
  }
  return true;
}

void VqCodec::save_state(CheckpointWriter& writer) const {
  TRAJCAT_CHECK(state_, "vq save: the codec is not fitted (call fit() first)");
  writer.put_json("vq.config", {{"format", "trajcat.vq"},
                                {"version", 1},
                                {"options", options_.to_json()},
                                {"action_dim", action_dim()}});
  writer.put_json("vq.normalizer", state_->normalizer.to_json());
  writer.put_json("vq.training", state_->training);
  writer.put_blob("vq.model", model_bytes(state_->model));
}

std::unique_ptr<VqCodec> VqCodec::from_checkpoint(const CheckpointReader& reader) {
  const std::string& path = reader.path();
  TRAJCAT_CHECK(reader.has("vq.config") && reader.has("vq.model") && reader.has("vq.normalizer"),
                "'{}' holds no VQ codec (sections vq.config, vq.normalizer, vq.model)", path);
  const json& config = reader.json("vq.config");
  std::unique_ptr<VqCodec> codec;
  int64_t action_dim = 0;
  try {
    TRAJCAT_CHECK(config.is_object() && config.value("format", "") == "trajcat.vq",
                  "not a trajcat.vq section");
    codec = std::make_unique<VqCodec>(VqCodecOptions::from_json(config.at("options")));
    action_dim = config.at("action_dim").get<int64_t>();
    TRAJCAT_CHECK(action_dim >= 1, "action_dim {} must be >= 1", action_dim);
  } catch (const json::exception& e) {
    fail("checkpoint '{}': bad section 'vq.config': {}", path, describe_json_error(e));
  } catch (const Error& e) {
    fail("checkpoint '{}': bad section 'vq.config': {}", path, e.what());
  }
  auto state = std::make_unique<State>();
  try {
    state->normalizer = data::Normalizer::from_json(reader.json("vq.normalizer"));
  } catch (const Error& e) {
    fail("checkpoint '{}': bad section 'vq.normalizer': {}", path, e.what());
  }
  TRAJCAT_CHECK(state->normalizer.dim() == action_dim,
                "checkpoint '{}': normalizer has {} dimensions, the VQ codec {}", path,
                state->normalizer.dim(), action_dim);
  state->model = VqModel(model_options(codec->options_, action_dim));
  try {
    torch::serialize::InputArchive archive;
    std::istringstream in(reader.blob("vq.model"));
    archive.load_from(in);
    state->model->load(archive);
  } catch (const c10::Error& e) {
    fail("checkpoint '{}': section 'vq.model' does not match the options: {}", path,
         e.what_without_backtrace());
  }
  state->model->eval();
  state->training = reader.has("vq.training") ? reader.json("vq.training") : json::object();
  codec->state_ = std::move(state);
  return codec;
}

// ---------------------------------------------------------------------------------------------
// Registry hooks (codec_factories.h).

std::unique_ptr<ActionCodec> make_vq_codec(const nlohmann::json& options) {
  return std::make_unique<VqCodec>(VqCodecOptions::from_json(options));
}

std::unique_ptr<ActionCodec> load_vq_codec(const CheckpointReader& reader) {
  return VqCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
