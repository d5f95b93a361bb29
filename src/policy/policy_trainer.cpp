#include "trajcat/policy/policy_trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <torch/optim/adamw.h>
#include <torch/utils.h>

#include "trajcat/core/error.h"
#include "trajcat/core/field_list.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/device.h"
#include "trajcat/nn/distributed.h"
#include "trajcat/nn/lr_schedule.h"
#include "trajcat/nn/trainer_scaffold.h"
#include "trajcat/policy/camera_input.h"
#include "trajcat/policy/flow_matching.h"
#include "trajcat/policy/observation.h"
#include "trajcat/policy/policy_checkpoint.h"

namespace trajcat::policy {
namespace {

using nlohmann::json;

data::Dataset load_demonstrations(const PolicyTrainOptions& o) {
  data::Dataset all;
  all.format = "mixed";
  for (const std::string& path : o.data) {
    data::LoadOptions lo;
    lo.episodes = data::EpisodeSelection::parse(o.episodes);
    lo.load_observations = true;
    lo.load_images = !o.cameras.empty();
    data::Dataset ds = data::load_dataset(path, lo);
    for (auto& e : ds.episodes) {
      // Drop the bulky simulator state: the policy never reads it.
      e.observations.erase("states");
      all.episodes.push_back(std::move(e));
    }
  }
  all.source = o.data.size() == 1 ? o.data.front() : "demonstrations";
  all.validate();
  return all;
}

std::string task_of(const data::Episode& e) { return e.task.empty() ? "default" : e.task; }

json identity_of(const PolicyTrainOptions& o) {
  json j = o.to_json();
  for (const char* key : {"resume", "stop_at", "threads", "quiet", "checkpoint_every", "out"}) {
    j.erase(key);
  }
  if (o.cameras.empty()) {  // a state policy's identity as before cameras (old runs resume)
    for (const char* key : {"cameras", "image_crop", "image_features"}) j.erase(key);
  }
  if (o.init_encoders.empty()) j.erase("init_encoders");
  return j;
}

double learning_rate(const PolicyTrainOptions& o, int64_t step) {
  return nn::warmup_cosine_lr(step, o.steps, o.warmup, o.lr, o.lr_min);
}

/// The demonstrations as the policy sees them: normalized observation rows per episode, the
/// task index of each episode, and the windows to train on.
struct Demonstrations {
  std::vector<ObsStream> streams;
  std::vector<CameraStream> cameras;
  std::vector<data::Array2f> obs_rows;  ///< per episode, normalized
  std::vector<std::string> tasks;
  std::vector<int64_t> episode_task;
  data::Normalizer obs_normalizer;
  std::vector<double> rates;
  std::unique_ptr<data::ChunkSampler> sampler;
};

Demonstrations prepare_demonstrations(const PolicyTrainOptions& o) {
  Demonstrations d;
  data::Dataset train = load_demonstrations(o);
  const data::Episode& first = train.episodes.front();
  d.cameras = select_cameras(first, o.cameras);
  d.streams = !o.obs.empty()      ? select_obs_streams(first, o.obs)
              : d.cameras.empty() ? default_obs_streams(first)
                                  : proprioceptive_streams(first);
  for (const auto& e : train.episodes) {
    for (const CameraStream& c : d.cameras) {
      auto it = e.images.find(c.name);
      TRAJCAT_CHECK(it != e.images.end() && it->second.height == c.height &&
                        it->second.width == c.width && it->second.channels == c.channels,
                    "{}: camera stream '{}' is missing or not {}×{}×{} as in {}", e.where(), c.name,
                    c.height, c.width, c.channels, first.where());
    }
  }
  for (const auto& e : train.episodes) {
    d.obs_rows.push_back(observation_matrix(e, d.streams));
    const std::string task = task_of(e);
    auto it = std::find(d.tasks.begin(), d.tasks.end(), task);
    if (it == d.tasks.end()) {
      d.tasks.push_back(task);
      it = d.tasks.end() - 1;
    }
    d.episode_task.push_back(it - d.tasks.begin());
  }
  std::vector<const data::Array2f*> obs_ptrs;
  for (const auto& a : d.obs_rows) obs_ptrs.push_back(&a);
  data::NormalizerOptions mean_std;
  mean_std.mode = data::NormMode::kMeanStd;
  d.obs_normalizer = data::Normalizer::fit(obs_ptrs, mean_std);
  for (auto& a : d.obs_rows) d.obs_normalizer.normalize(a);
  d.rates = train.rates();
  if (!o.quiet) {
    std::vector<std::string> names;
    for (const auto& s : d.streams) names.push_back(fmt::format("{}[{}]", s.name, s.dim));
    for (const auto& c : d.cameras) {
      names.push_back(fmt::format("{}[{}×{}×{}]", c.name, c.height, c.width, c.channels));
    }
    spdlog::info("demonstrations: {} episodes, {} frames, rates {} Hz, tasks [{}], obs {}",
                 train.episodes.size(), train.num_frames(), fmt::join(d.rates, "/"),
                 fmt::join(d.tasks, ", "), fmt::join(names, " "));
  }
  data::ChunkSpec spec;
  spec.window_s = o.window_s;
  d.sampler = std::make_unique<data::ChunkSampler>(std::move(train), spec, o.seed);
  return d;
}

/// The target representation; for cat and codecs also every window's targets, precomputed.
std::unique_ptr<TargetRepresentation> make_representation(const PolicyTrainOptions& o,
                                                          const data::ChunkSampler& sampler,
                                                          at::Tensor* window_targets) {
  if (o.representation == "raw") return make_raw_representation(sampler.dataset());
  if (o.representation == "cat") {
    if (!o.quiet) spdlog::info("encoding {} windows with '{}'", sampler.size(), o.tokenizer);
    return make_cat_representation(o.tokenizer, sampler, 256, window_targets);
  }
  if (!o.quiet) spdlog::info("encoding {} windows with '{}'", sampler.size(), o.codec);
  if (o.representation == "fast" || o.representation == "vq") {
    return make_token_representation(o.representation, o.codec, sampler, window_targets);
  }
  return make_codec_representation(o.codec, sampler, window_targets);
}

PolicyConfig policy_config(const PolicyTrainOptions& o, const Demonstrations& d,
                           const TargetRepresentation& representation) {
  PolicyConfig config = PolicyConfig::preset(o.preset);
  config.representation = o.representation;
  config.obs = d.streams;
  config.tasks = d.tasks;
  config.action_dim = d.sampler->dataset().action_dim();
  config.window_s = o.window_s;
  config.rates = d.rates;
  config.target_dim = representation.token_dim();
  config.target_tokens = representation.tokens(d.rates.back(), o.window_s);
  config.flow.sample_steps = o.sample_steps;
  config.vocab_size = representation.vocabulary();
  config.temperature = o.temperature;
  config.constrained_decoding = o.constrained_decoding;
  config.cameras = d.cameras;
  config.image_features = o.image_features;
  if (!d.cameras.empty()) {
    int64_t edge = d.cameras.front().height;
    for (const auto& c : d.cameras) edge = std::min({edge, c.height, c.width});
    config.image_crop =
        o.image_crop >= 0 ? o.image_crop : static_cast<int64_t>(std::lround(0.9 * edge));
  }
  config.validate();
  return config;
}

/// init_encoders: every camera's encoder weights from the checkpoint's camera of that name.
void init_image_encoders(const std::string& path, const PolicyConfig& config, PolicyNet& model) {
  LoadedPolicy from = load_policy_checkpoint(path);
  const PolicyConfig& pretrained = from.config;
  TRAJCAT_CHECK(!config.cameras.empty(), "--init-encoders '{}' needs --cameras", path);
  for (size_t i = 0; i < config.cameras.size(); ++i) {
    const CameraStream& camera = config.cameras[i];
    size_t j = 0;
    while (j < pretrained.cameras.size() && pretrained.cameras[j].name != camera.name) ++j;
    TRAJCAT_CHECK(j < pretrained.cameras.size(), "--init-encoders '{}': it has no camera '{}'",
                  path, camera.name);
    const CameraStream& other = pretrained.cameras[j];
    TRAJCAT_CHECK(pretrained.crop_of(other) == config.crop_of(camera) &&
                      other.channels == camera.channels &&
                      pretrained.image_features == config.image_features &&
                      pretrained.d_model == config.d_model,
                  "--init-encoders '{}': camera '{}' is encoded at crop {}, {} channels, width {}, "
                  "d_model {}; this policy needs {}, {}, {}, {}",
                  path, camera.name, pretrained.crop_of(other), other.channels,
                  pretrained.image_features, pretrained.d_model, config.crop_of(camera),
                  camera.channels, config.image_features, config.d_model);
    nn::copy_parameters(*from.model->image_encoder(j), *model->image_encoder(i));
  }
}

/// --resume: weights, optimizer and sampler state from o.out; returns its step.
int64_t resume_policy(const PolicyTrainOptions& o, const PolicyConfig& config, PolicyNet& model,
                      torch::optim::AdamW& optimizer, data::ChunkSampler& sampler) {
  LoadedPolicy loaded = load_policy_checkpoint(o.out);
  const nn::ResumePoint point = nn::check_resume(o.out, loaded.training, identity_of(o),
                                                 loaded.config.to_json(), config.to_json());
  nn::copy_parameters(*loaded.model, *model);
  nn::load_optimizer_state(loaded.optimizer_state, optimizer, o.out);
  sampler.set_state(point.sampler_state);
  if (!o.quiet) spdlog::info("resumed '{}' at step {}", o.out, point.step);
  return point.step;
}

/// This rank's rows of one global batch: observations, task ids, rates and targets.
struct PolicyBatch {
  at::Tensor obs, task, fs;
  Targets targets;
  int64_t rows = 0;
  int64_t first = 0;  ///< index of this rank's first row in the global batch
};

/// Row r's camera crops (random offsets from seed, step and the global row) after its
/// low-dimensional values.
void copy_camera_crops(const PolicyConfig& config, const data::Episode& episode, int64_t frame,
                       uint64_t seed, int64_t step, int64_t global_row, float* out) {
  for (const CameraStream& camera : config.cameras) {
    const data::ImageStream& frames = episode.images.at(camera.name);
    const int64_t crop = config.crop_of(camera);
    const CropOffset at = config.image_crop > 0 ? random_crop(camera, crop, seed, step, global_row)
                                                : centre_crop(camera, crop);
    crop_frame(frames.frame(frame), camera, crop, at, out);
    out += crop * crop * camera.channels;
  }
}

PolicyBatch next_batch(const PolicyTrainOptions& o, const Demonstrations& d,
                       const TargetRepresentation& representation, const at::Tensor& window_targets,
                       const PolicyConfig& config, int64_t step, const nn::Distributed& dist) {
  const int64_t obs_dim = config.obs_dim();
  const int64_t input_dim = config.input_dim();
  data::ChunkSampler& sampler = *d.sampler;
  // Every rank draws the global batch and keeps its shard (all of it at world size 1).
  const std::vector<int64_t> indices = dist.keep_shard(sampler.sample_indices(o.batch));
  PolicyBatch b;
  b.rows = static_cast<int64_t>(indices.size());
  b.first = dist.shard(o.batch).first;
  b.obs = at::empty({b.rows, input_dim}, at::kFloat);
  b.task = at::empty({b.rows}, at::kLong);
  b.fs = at::empty({b.rows}, at::kFloat);
  std::vector<data::Chunk> chunks;
  for (int64_t r = 0; r < b.rows; ++r) {
    const auto [e, s] = sampler.window(indices[static_cast<size_t>(r)]);
    b.fs[r] = sampler.dataset().episodes[static_cast<size_t>(e)].fs;
    const float* row = d.obs_rows[static_cast<size_t>(e)].row(s);
    float* input = b.obs.data_ptr<float>() + r * input_dim;
    std::copy(row, row + obs_dim, input);
    copy_camera_crops(config, sampler.dataset().episodes[static_cast<size_t>(e)], s, o.seed, step,
                      b.first + r, input + obs_dim);
    b.task[r] = d.episode_task[static_cast<size_t>(e)];
    if (window_targets.defined()) continue;
    data::Chunk c = sampler.chunk_at(indices[static_cast<size_t>(r)]);
    c.episode = e;
    chunks.push_back(std::move(c));
  }
  if (window_targets.defined()) {
    b.targets.values = window_targets.index_select(
        0, at::tensor(std::vector<int64_t>(indices.begin(), indices.end()), at::kLong));
    b.targets.mask = at::ones({b.rows, b.targets.values.size(1)}, at::kFloat);
  } else {
    b.targets = representation.encode(data::make_batch(chunks));
  }
  return b;
}

/// The batch on `device` (built on the CPU).
PolicyBatch to_device(PolicyBatch b, const c10::Device& device) {
  b.obs = b.obs.to(device);
  b.task = b.task.to(device);
  b.fs = b.fs.to(device);
  b.targets.values = b.targets.values.to(device);
  b.targets.mask = nn::to_device(b.targets.mask, device);
  return b;
}

/// The flow-matching loss of a batch at `step` (noise and τ of the global batch, seeded by
/// seed and step, so every rank and a resumed run draw the same).
at::Tensor flow_loss(const PolicyTrainOptions& o, const PolicyConfig& config, PolicyNet& model,
                     const PolicyBatch& b, int64_t step, nn::Distributed& dist) {
  at::Generator gen = at::detail::createCPUGenerator(o.seed * 0x9E3779B97F4A7C15ULL +
                                                     static_cast<uint64_t>(step) + 1);
  std::vector<int64_t> global_shape(b.targets.values.sizes().begin(),
                                    b.targets.values.sizes().end());
  global_shape[0] = o.batch;  // noise and τ of the global batch, this rank's rows
  // Drawn on the CPU (seeded there), so every device trains on the same noise.
  const c10::Device device = b.obs.device();
  const at::Tensor noise =
      at::randn(global_shape, gen, at::kFloat).narrow(0, b.first, b.rows).to(device);
  const at::Tensor tau =
      sample_tau(o.batch, config.flow, gen).narrow(0, b.first, b.rows).to(device);
  const at::Tensor x_tau = interpolate(b.targets.values, noise, tau);
  const at::Tensor u = velocity_target(b.targets.values, noise);
  const at::Tensor v = model->forward(b.obs, b.task, b.fs, x_tau, tau);
  const at::Tensor weight = b.targets.mask.unsqueeze(2);
  at::Tensor denominator = weight.sum() * b.targets.values.size(2);  // global when sharded
  if (dist.active()) denominator = at::scalar_tensor(dist.sum(denominator.item<double>()));
  return ((v - u).pow(2) * weight).sum() / denominator.to(at::kFloat).clamp_min(1);
}

/// The next-token loss of a fast / vq batch: cross-entropy of every position through the first
/// stop token (teacher forcing: the input is the start token, then the true stream).
at::Tensor token_loss(PolicyNet& model, const PolicyBatch& b, nn::Distributed& dist) {
  const at::Tensor ids = b.targets.values.squeeze(2).round().to(at::kLong);  // [B, L]
  const int64_t rows = ids.size(0), L = ids.size(1);
  const at::Tensor start = at::full({rows, 1}, model->start_token(), ids.options());
  const at::Tensor input = at::cat({start, ids.narrow(1, 0, L - 1)}, 1);
  const at::Tensor logits = model->token_logits(b.obs, b.task, b.fs, input);  // [B, L, V + 1]
  const at::Tensor stop = ids.eq(model->stop_token()).to(at::kLong);
  const at::Tensor weight = (stop.cumsum(1) - stop).eq(0).to(at::kFloat);  // through first stop
  const at::Tensor nll = -at::log_softmax(logits, 2).gather(2, ids.unsqueeze(2)).squeeze(2);
  at::Tensor denominator = weight.sum();  // global when sharded
  if (dist.active()) denominator = at::scalar_tensor(dist.sum(denominator.item<double>()));
  return (nll * weight).sum() / denominator.to(at::kFloat).clamp_min(1);
}

}  // namespace

void PolicyTrainOptions::validate() const {
  TRAJCAT_CHECK(!data.empty(), "no demonstrations given (--data PATH...)");
  TRAJCAT_CHECK(!out.empty(), "no output checkpoint given (--out)");
  const bool tokens = representation == "fast" || representation == "vq";
  TRAJCAT_CHECK(
      representation == "raw" || representation == "cat" || representation == "codec" || tokens,
      "--repr '{}': expected raw, cat, codec, fast or vq", representation);
  TRAJCAT_CHECK(!tokens || !codec.empty(),
                "--repr {} needs --codec FILE.codec (a fitted {} codec, e.g. from bench-codecs)",
                representation, representation);
  TRAJCAT_CHECK(std::isfinite(temperature) && temperature >= 0,
                "--temperature {}: must be finite and ≥ 0 (0 = greedy)", temperature);
  TRAJCAT_CHECK(representation != "cat" || !tokenizer.empty(),
                "--repr cat needs --tokenizer CAT.ckpt");
  TRAJCAT_CHECK(representation != "codec" || !codec.empty(),
                "--repr codec needs --codec FILE.codec (a fitted continuous codec)");
  TRAJCAT_CHECK(std::isfinite(window_s) && window_s > 0, "--window {} s must be positive",
                window_s);
  TRAJCAT_CHECK(steps >= 1, "--steps {}: must be at least 1", steps);
  TRAJCAT_CHECK(batch >= 1, "--batch {}: must be at least 1", batch);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0, "--lr {}: must be positive", lr);
  TRAJCAT_CHECK(std::isfinite(lr_min) && lr_min >= 0 && lr_min <= lr,
                "--lr-min {}: must be in [0, lr = {}]", lr_min, lr);
  TRAJCAT_CHECK(warmup >= 0, "--warmup {}: must be ≥ 0", warmup);
  TRAJCAT_CHECK(grad_clip > 0, "gradient clip {} must be positive", grad_clip);
  TRAJCAT_CHECK(sample_steps >= 1, "--sample-steps {}: must be at least 1", sample_steps);
  TRAJCAT_CHECK(checkpoint_every >= 1, "--checkpoint-every {}: must be at least 1",
                checkpoint_every);
  TRAJCAT_CHECK(stop_at >= 0, "--stop-at {}: must be ≥ 0", stop_at);
  TRAJCAT_CHECK(threads >= 0, "--threads {}: must be ≥ 0", threads);
  nn::parse_device(device);
  TRAJCAT_CHECK(image_crop >= -1, "--image-crop {}: must be ≥ 0 (or -1 = 90 % of the frame)",
                image_crop);
  TRAJCAT_CHECK(image_features >= 4 && image_features % 2 == 0,
                "--image-features {}: must be even and ≥ 4", image_features);
}

/// The one list of PolicyTrainOptions' recorded fields (core/field_list.h; `distributed` is
/// the process group, not part of the run).
template <class Self, class Fields>
static fields::For<Self, PolicyTrainOptions> visit_fields(Self& o, Fields& f) {
  f("data", o.data);
  f("out", o.out);
  f("representation", o.representation);
  f("tokenizer", o.tokenizer);
  f("codec", o.codec);
  f("preset", o.preset);
  f("obs", o.obs);
  f("cameras", o.cameras);
  f("image_crop", o.image_crop);
  f("image_features", o.image_features);
  f("init_encoders", o.init_encoders);
  f("episodes", o.episodes);
  f("window_s", o.window_s);
  f("sample_steps", o.sample_steps);
  f("temperature", o.temperature);
  f("constrained_decoding", o.constrained_decoding);
  nn::visit_common_training_fields(o, f);
}

json PolicyTrainOptions::to_json() const { return fields::to_json(*this); }

namespace {

/// What a policy step trains and reads.
struct Trainee {
  const PolicyConfig& config;
  const Demonstrations& demos;
  const TargetRepresentation& representation;
  const at::Tensor& window_targets;
  PolicyNet& model;
  torch::optim::AdamW& optimizer;
};

/// One optimizer step at `step` (0-based, all ranks together); its metrics record.
json policy_step(const PolicyTrainOptions& o, const Trainee& t, nn::Distributed& dist,
                 int64_t step) {
  const double lr = learning_rate(o, step);
  nn::set_learning_rate(t.optimizer, lr);
  const PolicyBatch batch =
      to_device(next_batch(o, t.demos, t.representation, t.window_targets, t.config, step, dist),
                nn::module_device(*t.model));
  const at::Tensor loss = t.config.autoregressive()
                              ? token_loss(t.model, batch, dist)
                              : flow_loss(o, t.config, t.model, batch, step, dist);
  nn::clear_gradients(t.optimizer);
  loss.backward();
  std::vector<double> loss_sum{loss.item<double>()};
  dist.sum_gradients(t.model->parameters(), &loss_sum);  // world size 1: nothing
  const double grad_norm = nn::clip_and_step(t.optimizer, o.grad_clip);
  const double value = loss_sum[0];
  TRAJCAT_CHECK(std::isfinite(value), "policy training diverged at step {}: loss is {}", step + 1,
                value);
  return {{"step", step + 1}, {"loss", value}, {"lr", lr}, {"grad_norm", grad_norm}};
}

/// Per action dimension, its kind in the training data ("absolute", "delta", "gripper").
json action_kinds(const data::Dataset& dataset) {
  json kinds = json::array();
  if (dataset.episodes.empty()) return kinds;
  const data::Episode& e = dataset.episodes.front();
  for (int64_t d = 0; d < e.action_dim(); ++d) kinds.push_back(data::to_string(e.kind(d)));
  return kinds;
}

/// The checkpoint's training section: what resume reads (action_kinds: what the server reports).
json training_json(const PolicyTrainOptions& o, const data::ChunkSampler& sampler,
                   int64_t parameters, int64_t step) {
  return {{"step", step},
          {"action_kinds", action_kinds(sampler.dataset())},
          {"options", o.to_json()},
          {"identity", identity_of(o)},
          {"sampler_state", sampler.state()},
          {"train_episodes", sampler.dataset().episodes.size()},
          {"train_frames", sampler.dataset().num_frames()},
          {"parameters", parameters}};
}

}  // namespace

PolicyTrainResult train_policy(const PolicyTrainOptions& o) {
  o.validate();
  nn::set_training_threads(o.threads);
  const auto wall_start = std::chrono::steady_clock::now();
  const std::shared_ptr<nn::Distributed> dist =
      o.distributed ? o.distributed : nn::Distributed::single();

  Demonstrations demos = prepare_demonstrations(o);
  data::ChunkSampler& sampler = *demos.sampler;
  at::Tensor window_targets;  // cat and codecs: [W, K, D_z]
  const std::unique_ptr<TargetRepresentation> representation =
      make_representation(o, sampler, &window_targets);
  const PolicyConfig config = policy_config(o, demos, *representation);
  PolicyNet model = nn::build_seeded(o.seed, [&] { return PolicyNet(config); });
  if (!o.init_encoders.empty()) init_image_encoders(o.init_encoders, config, model);
  // Built and seeded on the CPU, so every device starts alike.
  model->to(nn::parse_device(o.device));
  torch::optim::AdamW optimizer(model->parameters(),
                                torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  int64_t step = o.resume ? resume_policy(o, config, model, optimizer, sampler) : 0;
  dist->broadcast(model->parameters());  // every rank starts from rank 0's weights
  int64_t parameters = 0;
  for (const auto& p : model->parameters()) parameters += p.numel();

  nn::TrainingLoop loop({fmt::format("train-policy {}", o.representation), o.out, o.steps,
                         o.stop_at, o.checkpoint_every, o.resume, step, o.quiet, dist->is_main()});
  std::deque<double> recent;
  model->train();
  const Trainee trainee{config, demos, *representation, window_targets, model, optimizer};
  while (step < loop.last()) {
    const json record = policy_step(o, trainee, *dist, step);
    ++step;
    const double value = record["loss"].get<double>();
    recent.push_back(value);
    if (recent.size() > 100) recent.pop_front();
    loop.log(step, record, {{"loss", value}, {"lr", record["lr"].get<double>()}});
    if (loop.checkpoint_due(step)) {
      if (dist->is_main()) {
        save_policy_checkpoint(o.out, config, demos.obs_normalizer, *representation, model,
                               &optimizer, training_json(o, sampler, parameters, step));
      }
      dist->wait_for_main();  // wait while rank 0 writes
    }
  }
  loop.finish();

  PolicyTrainResult result;
  result.step = step;
  result.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  double sum = 0;
  for (double v : recent) sum += v;
  result.final_loss = recent.empty() ? 0.0 : sum / static_cast<double>(recent.size());
  result.metrics_path = loop.metrics_path();
  return result;
}

}  // namespace trajcat::policy
