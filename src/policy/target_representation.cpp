#include "trajcat/policy/target_representation.h"

#include <algorithm>
#include <cmath>

#include <ATen/ATen.h>
#include <fmt/ranges.h>
#include <torch/utils.h>

#include "token_representation.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/codec/cat_checkpoint.h"
#include "trajcat/codec/cat_tokenizer.h"
#include "trajcat/codec/chunk_tensors.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::policy {
namespace {

using nlohmann::json;

at::Tensor batch_actions(const data::ChunkBatch& b) {
  return at::from_blob(const_cast<float*>(b.actions.data()), {b.batch, b.steps, b.dim}, at::kFloat)
      .clone();
}

at::Tensor batch_mask(const data::ChunkBatch& b) {
  return at::from_blob(const_cast<uint8_t*>(b.mask.data()), {b.batch, b.steps}, at::kByte)
      .to(at::kFloat);
}

at::Tensor batch_fs(const data::ChunkBatch& b) {
  return at::from_blob(const_cast<float*>(b.fs.data()), {b.batch}, at::kFloat).clone();
}

void check_decode_times(const std::vector<double>& times) {
  for (size_t i = 0; i < times.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(times[i]) && times[i] >= 0,
                  "decode_at: time {} is {} s (expected finite and ≥ 0)", i, times[i]);
  }
}

/// Sorted times (non-decreasing, ≥ 0) with the decoder's causal context added: queries every
/// 1 / fs back from times[0] to 0, and every 1 / fs inside gaps wider than 1.5 steps. rows[i]
/// is the index of times[i] in the result.
std::vector<double> with_causal_context(const std::vector<double>& times, double fs,
                                        std::vector<size_t>& rows) {
  const double step = 1.0 / fs;
  std::vector<double> q;
  const int64_t before = static_cast<int64_t>(std::floor(times[0] / step + 1e-6));
  for (int64_t k = before; k >= 1; --k) {
    q.push_back(std::max(0.0, times[0] - static_cast<double>(k) * step));
  }
  rows.clear();
  for (size_t i = 0; i < times.size(); ++i) {
    if (i > 0) {
      TRAJCAT_CHECK(times[i] >= times[i - 1], "decode_at: time {} ({} s) is before time {} ({} s)",
                    i, times[i], i - 1, times[i - 1]);
      for (double t = times[i - 1] + step; t < times[i] - 0.5 * step; t += step) q.push_back(t);
    }
    rows.push_back(q.size());
    q.push_back(times[i]);
  }
  return q;
}

int64_t steps_for(double fs, double window_s) {
  const int64_t n = std::llround(fs * window_s);
  TRAJCAT_CHECK(n >= 1, "{} Hz × {} s gives no action steps", fs, window_s);
  return n;
}

class RawRepresentation : public TargetRepresentation {
 public:
  explicit RawRepresentation(data::Normalizer normalizer) : normalizer_(std::move(normalizer)) {}
  std::string name() const override { return "raw"; }
  int64_t tokens(double fs, double window_s) const override { return steps_for(fs, window_s); }
  int64_t token_dim() const override { return normalizer_.dim(); }

  Targets encode(const data::ChunkBatch& batch) const override {
    TRAJCAT_CHECK(batch.dim == normalizer_.dim(), "raw targets: chunks have {} dims, expected {}",
                  batch.dim, normalizer_.dim());
    std::vector<float> values = batch.actions;
    normalizer_.normalize(values.data(), batch.batch * batch.steps);
    Targets t;
    t.values =
        at::from_blob(values.data(), {batch.batch, batch.steps, batch.dim}, at::kFloat).clone();
    t.mask = batch_mask(batch);
    return t;
  }

  data::Array2f decode(const at::Tensor& targets, double fs, int64_t n) const override {
    (void)fs;
    TRAJCAT_CHECK(targets.dim() == 2 && targets.size(1) == normalizer_.dim() && n >= 1 &&
                      n <= targets.size(0),
                  "raw decode: targets {} cannot give {} steps of {} dims", targets.sizes().vec(),
                  n, normalizer_.dim());
    at::Tensor rows = targets.narrow(0, 0, n).to(at::kFloat).contiguous();
    data::Array2f out(n, normalizer_.dim());
    std::copy(rows.data_ptr<float>(), rows.data_ptr<float>() + rows.numel(), out.values.begin());
    normalizer_.denormalize(out);
    return out;
  }

  void save(CheckpointWriter& writer) const override {
    writer.put_json("representation", {{"name", "raw"}, {"normalizer", normalizer_.to_json()}});
  }

 private:
  data::Normalizer normalizer_;
};

/// The tokenizer checkpoint embedded as a blob, verified like a file.
codec::CatTokenizer tokenizer_from_bytes(const std::string& bytes, const std::string& where) {
  try {
    CheckpointReader reader =
        CheckpointReader::from_bytes(bytes, where + " (embedded CAT tokenizer)");
    return codec::CatTokenizer(codec::read_cat_checkpoint(reader), where);
  } catch (const Error& e) {
    fail("{}: embedded CAT tokenizer: {}", where, e.what());
  }
}

class CatRepresentation : public TargetRepresentation {
 public:
  CatRepresentation(std::string tokenizer_bytes, codec::CatTokenizer tokenizer, at::Tensor mean,
                    at::Tensor std)
      : bytes_(std::move(tokenizer_bytes)),
        tokenizer_(std::move(tokenizer)),
        mean_(std::move(mean)),
        std_(std::move(std)) {}

  std::string name() const override { return "cat"; }
  int64_t tokens(double, double) const override { return tokenizer_.num_latents(); }
  int64_t token_dim() const override { return tokenizer_.latent_dim(); }

  at::Tensor raw_latents(const data::ChunkBatch& batch) const {
    return tokenizer_.encode_batch(batch_actions(batch), batch_fs(batch),
                                   batch_mask(batch).to(at::kBool));
  }

  Targets encode(const data::ChunkBatch& batch) const override {
    Targets t;
    t.values = (raw_latents(batch) - mean_) / std_;
    t.mask = at::ones({batch.batch, tokenizer_.num_latents()}, at::kFloat);
    return t;
  }

  data::Array2f decode(const at::Tensor& targets, double fs, int64_t n) const override {
    return tokenizer_.decode(latents(targets), fs, n);
  }

  /// CAT's decoder is continuous in time, and causal over its queries: the action at t
  /// attends to the queries before it, which in training are the steps of a chunk at about
  /// 1 / fs from 0. So the asked times are decoded together with that context (queries every
  /// 1 / fs back from the first time to the window start, and in gaps wider than a step) and
  /// only their rows are returned. On the step grid this is decode() at those steps.
  data::Array2f decode_at(const at::Tensor& targets, double fs, int64_t /*n*/,
                          const std::vector<double>& times) const override {
    check_decode_times(times);
    if (times.empty()) return data::Array2f(0, tokenizer_.action_dim());
    std::vector<size_t> rows;
    const std::vector<double> queries = with_causal_context(times, fs, rows);
    const data::Array2f all = tokenizer_.decode_at(latents(targets), queries, fs);
    data::Array2f out(static_cast<int64_t>(times.size()), all.cols);
    for (size_t i = 0; i < rows.size(); ++i) {
      std::copy(all.row(static_cast<int64_t>(rows[i])),
                all.row(static_cast<int64_t>(rows[i])) + all.cols,
                out.row(static_cast<int64_t>(i)));
    }
    return out;
  }

  /// Standardized targets [K, D_z] → the tokenizer's latents.
  at::Tensor latents(const at::Tensor& targets) const {
    TRAJCAT_CHECK(targets.dim() == 2 && targets.size(0) == tokenizer_.num_latents() &&
                      targets.size(1) == tokenizer_.latent_dim(),
                  "cat decode: targets {} are not [{}, {}]", targets.sizes().vec(),
                  tokenizer_.num_latents(), tokenizer_.latent_dim());
    return targets.to(at::kFloat) * std_ + mean_;
  }

  void save(CheckpointWriter& writer) const override {
    writer.put_json("representation", {{"name", "cat"},
                                       {"latents", tokenizer_.num_latents()},
                                       {"latent_dim", tokenizer_.latent_dim()},
                                       {"mean", to_vector(mean_)},
                                       {"std", to_vector(std_)}});
    writer.put_blob("tokenizer", bytes_);
  }

  const codec::CatTokenizer& tokenizer() const { return tokenizer_; }

  static std::vector<float> to_vector(const at::Tensor& t) {
    at::Tensor c = t.contiguous().to(at::kFloat);
    return {c.data_ptr<float>(), c.data_ptr<float>() + c.numel()};
  }

 private:
  std::string bytes_;
  codec::CatTokenizer tokenizer_;
  at::Tensor mean_, std_;  ///< [K, D_z]
};

/// Codes of a continuous ActionCodec as [R, C] targets, standardized per value.
class CodecRepresentation : public TargetRepresentation {
 public:
  CodecRepresentation(std::string bytes, std::unique_ptr<codec::ActionCodec> codec,
                      std::vector<int64_t> shape, at::Tensor mean, at::Tensor std)
      : bytes_(std::move(bytes)),
        codec_(std::move(codec)),
        shape_(std::move(shape)),
        mean_(std::move(mean)),
        std_(std::move(std)) {}

  std::string name() const override { return "codec"; }
  int64_t tokens(double, double) const override { return shape_[0]; }
  int64_t token_dim() const override { return shape_[1]; }

  /// [B, R, C] codes of the batch's chunks, not standardized.
  at::Tensor raw_codes(const data::ChunkBatch& batch) const {
    at::Tensor out = at::empty({batch.batch, shape_[0], shape_[1]}, at::kFloat);
    for (int64_t b = 0; b < batch.batch; ++b) {
      data::Array2f chunk(batch.steps, batch.dim);
      const float* src = batch.actions.data() + b * batch.steps * batch.dim;
      std::copy(src, src + batch.steps * batch.dim, chunk.values.begin());
      codec::Code code = codec_->encode(chunk, batch.fs[static_cast<size_t>(b)]);
      TRAJCAT_CHECK(code.shape == shape_, "{} codec: code shape changed between chunks",
                    codec_->name());
      std::copy(code.values.begin(), code.values.end(), out[b].data_ptr<float>());
    }
    return out;
  }

  Targets encode(const data::ChunkBatch& batch) const override {
    Targets t;
    t.values = (raw_codes(batch) - mean_) / std_;
    t.mask = at::ones({batch.batch, shape_[0]}, at::kFloat);
    return t;
  }

  data::Array2f decode(const at::Tensor& targets, double fs, int64_t n) const override {
    TRAJCAT_CHECK(
        targets.dim() == 2 && targets.size(0) == shape_[0] && targets.size(1) == shape_[1],
        "codec decode: targets {} are not [{}, {}]", targets.sizes().vec(), shape_[0], shape_[1]);
    at::Tensor v = (targets.to(at::kFloat) * std_ + mean_).contiguous();
    codec::Code code;
    code.values.assign(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
    code.shape = shape_;
    return codec_->decode(code, fs, n);
  }

  void save(CheckpointWriter& writer) const override {
    writer.put_json("representation", {{"name", "codec"},
                                       {"codec", codec_->name()},
                                       {"label", codec_->label()},
                                       {"shape", shape_},
                                       {"mean", CatRepresentation::to_vector(mean_)},
                                       {"std", CatRepresentation::to_vector(std_)}});
    writer.put_blob("codec", bytes_);
  }

 private:
  std::string bytes_;
  std::unique_ptr<codec::ActionCodec> codec_;
  std::vector<int64_t> shape_;
  at::Tensor mean_, std_;  ///< [R, C]
};

/// Mean and std per element over every window's target, [rows, cols]; the windows' targets in
/// window order when `all` is given. `encode` maps a batch of equal-N chunks to [B, rows, cols].
template <typename Encode>
std::pair<at::Tensor, at::Tensor> window_statistics(const data::ChunkSampler& windows,
                                                    int64_t batch, Encode encode,
                                                    at::Tensor* all_out) {
  at::Tensor sum, sq;
  int64_t count = 0;
  std::vector<data::Chunk> pending;
  std::vector<at::Tensor> all;
  auto flush = [&] {
    if (pending.empty()) return;
    at::Tensor z = encode(data::make_batch(pending)).to(at::kDouble);
    if (all_out) all.push_back(z.to(at::kFloat));
    if (!sum.defined()) {
      sum = at::zeros(z.sizes().slice(1), at::kDouble);
      sq = at::zeros(z.sizes().slice(1), at::kDouble);
    }
    sum += z.sum(0);
    sq += (z * z).sum(0);
    count += z.size(0);
    pending.clear();
  };
  for (int64_t i = 0; i < windows.size(); ++i) {
    data::Chunk c = windows.chunk_at(i);
    if (!pending.empty() &&
        (pending.front().steps() != c.steps() || static_cast<int64_t>(pending.size()) >= batch)) {
      flush();
    }
    pending.push_back(std::move(c));
  }
  flush();
  at::Tensor mean = (sum / count).to(at::kFloat);
  at::Tensor var = (sq / count).to(at::kFloat) - mean * mean;
  at::Tensor std = at::sqrt(at::clamp_min(var, 1e-8));
  if (all_out) *all_out = (at::cat(all, 0) - mean) / std;
  return {mean, std};
}

}  // namespace

data::Array2f TargetRepresentation::decode_at(const at::Tensor& targets, double fs, int64_t n,
                                              const std::vector<double>& times) const {
  check_decode_times(times);
  const data::Array2f steps = decode(targets, fs, n);
  data::Array2f out(static_cast<int64_t>(times.size()), steps.cols);
  for (size_t i = 0; i < times.size(); ++i) {
    const double u = std::min(times[i] * fs, static_cast<double>(steps.rows - 1));
    const int64_t lo = static_cast<int64_t>(std::floor(u));
    const int64_t hi = std::min(lo + 1, steps.rows - 1);
    const float w = static_cast<float>(u - static_cast<double>(lo));
    for (int64_t d = 0; d < steps.cols; ++d) {
      out.at(static_cast<int64_t>(i), d) = (1 - w) * steps.at(lo, d) + w * steps.at(hi, d);
    }
  }
  return out;
}

std::unique_ptr<TargetRepresentation> make_raw_representation(const data::Dataset& train) {
  return std::make_unique<RawRepresentation>(data::Normalizer::fit(train));
}

std::unique_ptr<TargetRepresentation> make_cat_representation(const std::string& tokenizer_path,
                                                              const data::ChunkSampler& windows,
                                                              int64_t batch,
                                                              at::Tensor* window_targets) {
  std::string bytes = read_file(tokenizer_path);
  codec::CatTokenizer tokenizer(codec::load_cat_checkpoint(tokenizer_path), tokenizer_path);
  const int64_t D = windows.dataset().action_dim();
  TRAJCAT_CHECK(tokenizer.action_dim() == D,
                "tokenizer '{}' encodes {}-dimensional actions; the data has {}", tokenizer_path,
                tokenizer.action_dim(), D);
  const int64_t K = tokenizer.num_latents(), Dz = tokenizer.latent_dim();
  CatRepresentation probe(bytes, tokenizer, at::zeros({K, Dz}), at::ones({K, Dz}));
  auto [mean, std] = window_statistics(
      windows, batch, [&](const data::ChunkBatch& b) { return probe.raw_latents(b); },
      window_targets);
  return std::make_unique<CatRepresentation>(std::move(bytes), std::move(tokenizer), mean, std);
}

std::unique_ptr<TargetRepresentation> make_codec_representation(const std::string& codec_path,
                                                                const data::ChunkSampler& windows,
                                                                at::Tensor* window_targets) {
  std::string bytes = read_file(codec_path);
  std::unique_ptr<codec::ActionCodec> codec = codec::load_codec(codec_path);
  TRAJCAT_CHECK(!codec->discrete(),
                "'{}' is the discrete codec '{}': a flow-matching policy needs a continuous code "
                "(dct, bspline, raw, cat); discrete codes are --repr fast or --repr vq (an "
                "autoregressive head)",
                codec_path, codec->label());
  const int64_t D = windows.dataset().action_dim();
  TRAJCAT_CHECK(codec->action_dim() == D,
                "codec '{}' encodes {}-dimensional actions; the data has {}", codec_path,
                codec->action_dim(), D);
  const data::Chunk first = windows.chunk_at(0);
  const codec::Code probe_code = codec->encode(first.actions, first.fs);
  TRAJCAT_CHECK(probe_code.shape.size() == 2, "codec '{}': code shape has {} axes, expected 2",
                codec_path, probe_code.shape.size());
  const std::vector<int64_t> shape = probe_code.shape;
  CodecRepresentation probe(bytes, codec::load_codec(codec_path), shape,
                            at::zeros({shape[0], shape[1]}), at::ones({shape[0], shape[1]}));
  auto [mean, std] = window_statistics(
      windows, 256, [&](const data::ChunkBatch& b) { return probe.raw_codes(b); }, window_targets);
  return std::make_unique<CodecRepresentation>(std::move(bytes), std::move(codec), shape, mean,
                                               std);
}

std::unique_ptr<TargetRepresentation> load_representation(const CheckpointReader& reader) {
  const json& r = reader.json("representation");
  const std::string name = r.value("name", "");
  if (name == "raw") {
    return std::make_unique<RawRepresentation>(data::Normalizer::from_json(r.at("normalizer")));
  }
  if (name == "fast" || name == "vq") return load_token_representation(reader);
  if (name == "codec") {
    std::unique_ptr<codec::ActionCodec> codec = codec::load_codec(
        CheckpointReader::from_bytes(reader.blob("codec"), reader.path() + " (embedded codec)"));
    const std::vector<int64_t> shape = r.at("shape").get<std::vector<int64_t>>();
    TRAJCAT_CHECK(shape.size() == 2 && shape[0] >= 1 && shape[1] >= 1,
                  "policy checkpoint '{}': bad code shape", reader.path());
    auto tensor_of = [&](const char* key) {
      std::vector<float> v = r.at(key).get<std::vector<float>>();
      TRAJCAT_CHECK(static_cast<int64_t>(v.size()) == shape[0] * shape[1],
                    "policy checkpoint '{}': code {} has {} values, expected {}", reader.path(),
                    key, v.size(), shape[0] * shape[1]);
      return at::from_blob(v.data(), {shape[0], shape[1]}, at::kFloat).clone();
    };
    return std::make_unique<CodecRepresentation>(reader.blob("codec"), std::move(codec), shape,
                                                 tensor_of("mean"), tensor_of("std"));
  }
  TRAJCAT_CHECK(name == "cat", "policy checkpoint '{}': unknown representation '{}'", reader.path(),
                name);
  codec::CatTokenizer tokenizer = tokenizer_from_bytes(reader.blob("tokenizer"), reader.path());
  const int64_t K = tokenizer.num_latents(), Dz = tokenizer.latent_dim();
  auto tensor_of = [&](const char* key) {
    std::vector<float> v = r.at(key).get<std::vector<float>>();
    TRAJCAT_CHECK(static_cast<int64_t>(v.size()) == K * Dz,
                  "policy checkpoint '{}': latent {} has {} values, expected {}", reader.path(),
                  key, v.size(), K * Dz);
    return at::from_blob(v.data(), {K, Dz}, at::kFloat).clone();
  };
  return std::make_unique<CatRepresentation>(reader.blob("tokenizer"), std::move(tokenizer),
                                             tensor_of("mean"), tensor_of("std"));
}

}  // namespace trajcat::policy
