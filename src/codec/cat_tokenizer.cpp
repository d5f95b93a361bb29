#include "trajcat/codec/cat_tokenizer.h"

#include <cmath>

#include <ATen/ATen.h>
#include <c10/core/InferenceMode.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/device.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {
namespace {

at::Tensor rate_tensor(double fs, const char* where) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "{}: rate must be a positive number of Hz, got {}",
                where, fs);
  return at::full({1}, fs, at::kFloat);
}

at::Tensor to_tensor(const data::Array2f& a) {
  return at::from_blob(const_cast<float*>(a.values.data()), {a.rows, a.cols}, at::kFloat).clone();
}

data::Array2f to_array(const at::Tensor& t) {
  at::Tensor c = t.to(at::kFloat).contiguous().cpu();
  data::Array2f a(c.size(0), c.size(1));
  std::copy(c.data_ptr<float>(), c.data_ptr<float>() + c.numel(), a.values.begin());
  return a;
}

}  // namespace

CatTokenizer CatTokenizer::load(const std::string& path, const std::string& device) {
  const c10::Device where = nn::parse_device(device);  // before the checkpoint is read
  CatTokenizer tokenizer(load_cat_checkpoint(path), path);
  tokenizer.model_->to(where);
  return tokenizer;
}

c10::Device CatTokenizer::device() const { return nn::module_device(*model_); }

CatTokenizer::CatTokenizer(LoadedCat loaded, std::string path)
    : loaded_(std::move(loaded)), path_(std::move(path)) {
  model_ = loaded_.model;
  model_->eval();
}

int64_t CatTokenizer::steps_for(double fs) const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "rate must be a positive number of Hz, got {}", fs);
  const auto& t = loaded_.training;
  if (t.contains("chunk") && t["chunk"].is_number_integer() && t["chunk"].get<int64_t>() > 0) {
    return t["chunk"].get<int64_t>();
  }
  double window = t.value("window_s", 1.0);
  int64_t n = std::llround(fs * window);
  TRAJCAT_CHECK(n >= 1, "a {} s window at {} Hz holds no step", window, fs);
  return n;
}

at::Tensor CatTokenizer::normalize(const at::Tensor& actions) const {
  TRAJCAT_CHECK(actions.dim() >= 1 && actions.size(-1) == action_dim(),
                "actions {} should end in the action dimension {}", nn::shape_of(actions),
                action_dim());
  at::Tensor out = actions.to(at::kFloat).contiguous().cpu().clone();
  loaded_.normalizer.normalize(out.data_ptr<float>(), out.numel() / action_dim());
  return out;
}

at::Tensor CatTokenizer::denormalize(const at::Tensor& actions) const {
  TRAJCAT_CHECK(actions.dim() >= 1 && actions.size(-1) == action_dim(),
                "actions {} should end in the action dimension {}", nn::shape_of(actions),
                action_dim());
  at::Tensor out = actions.to(at::kFloat).contiguous().cpu().clone();
  loaded_.normalizer.denormalize(out.data_ptr<float>(), out.numel() / action_dim());
  return out;
}

namespace {

/// The rates [B] of a batch of chunks values [B, N, D], as contiguous CPU floats.
at::Tensor chunk_rates(const at::Tensor& values, const at::Tensor& fs) {
  TRAJCAT_CHECK(values.dim() == 3, "actions should be [B, N, D], got {}", nn::shape_of(values));
  TRAJCAT_CHECK(fs.dim() == 1 && fs.size(0) == values.size(0),
                "rates {} do not match a batch of {} chunks", nn::shape_of(fs), values.size(0));
  return fs.to(at::kFloat).cpu().contiguous();
}

}  // namespace

at::Tensor CatTokenizer::to_model_units(const at::Tensor& actions, const at::Tensor& fs) const {
  const data::RateUnits& units = loaded_.rate_units;
  if (units.identity()) return normalize(actions);
  at::Tensor out = actions.to(at::kFloat).contiguous().cpu().clone();
  units.chunks_to_rate_free(out.data_ptr<float>(), out.size(0), out.size(1), out.size(2),
                            chunk_rates(out, fs).data_ptr<float>());
  return normalize(out);
}

at::Tensor CatTokenizer::from_model_units(const at::Tensor& values, const at::Tensor& fs) const {
  at::Tensor out = denormalize(values);
  const data::RateUnits& units = loaded_.rate_units;
  if (units.identity()) return out;
  units.chunks_from_rate_free(out.data_ptr<float>(), out.size(0), out.size(1), out.size(2),
                              chunk_rates(out, fs).data_ptr<float>());
  return out;
}

at::Tensor CatTokenizer::encode_batch(const at::Tensor& actions, const at::Tensor& fs,
                                      const at::Tensor& mask) const {
  torch::NoGradGuard no_grad;
  TRAJCAT_CHECK(actions.dim() == 3, "encode: actions should be [B, N, D], got {}",
                nn::shape_of(actions));
  const c10::Device d = device();
  const at::Tensor x = nn::to_device(to_model_units(actions, fs), d);
  const at::Tensor rate = nn::to_device(fs, d), real = nn::to_device(mask, d);
  at::Tensor z = model_->encode(x, rate, real);
  if (refine_.steps > 0) z = refine_latents(model_, z, x, rate, real, {}, refine_);
  return z.cpu();
}

at::Tensor CatTokenizer::encode(const data::Array2f& chunk, double fs) const {
  TRAJCAT_CHECK(chunk.rows >= 1, "encode: the chunk has no steps");
  TRAJCAT_CHECK(chunk.cols == action_dim(),
                "encode: chunk has {} action dimensions, the "
                "tokenizer was trained on {}",
                chunk.cols, action_dim());
  return encode_batch(to_tensor(chunk).unsqueeze(0), rate_tensor(fs, "encode")).squeeze(0);
}

at::Tensor CatTokenizer::encode_at_batch(const at::Tensor& actions, const at::Tensor& timestamps,
                                         const at::Tensor& fs, const at::Tensor& mask) const {
  torch::NoGradGuard no_grad;
  TRAJCAT_CHECK(actions.dim() == 3, "encode_at: actions should be [B, N, D], got {}",
                nn::shape_of(actions));
  const c10::Device d = device();
  const at::Tensor x = nn::to_device(to_model_units(actions, fs), d);
  const at::Tensor times = nn::to_device(timestamps, d);
  const at::Tensor rate = nn::to_device(fs, d), real = nn::to_device(mask, d);
  at::Tensor z = model_->encode_at(x, times, rate, real);
  if (refine_.steps > 0) {
    // The decoder's times start at each chunk's first step, as the encoder's do.
    const at::Tensor from_start = times.to(x.scalar_type()) - times.narrow(1, 0, 1);
    z = refine_latents(model_, z, x, rate, real, from_start, refine_);
  }
  return z.cpu();
}

void CatTokenizer::set_refinement(const LatentRefineOptions& refine) {
  refine.validate();
  refine_ = refine;
}

at::Tensor CatTokenizer::encode_at(const data::Array2f& chunk, const std::vector<double>& times,
                                   double fs) const {
  TRAJCAT_CHECK(chunk.rows >= 1, "encode_at: the chunk has no steps");
  TRAJCAT_CHECK(chunk.cols == action_dim(),
                "encode_at: chunk has {} action dimensions, the tokenizer was trained on {}",
                chunk.cols, action_dim());
  TRAJCAT_CHECK(static_cast<int64_t>(times.size()) == chunk.rows,
                "encode_at: {} times for a chunk of {} steps", times.size(), chunk.rows);
  std::vector<double> relative(times.size());
  for (size_t i = 0; i < times.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(times[i]), "encode_at: time {} of step {} is not finite", times[i],
                  i);
    relative[i] = times[i] - times[0];  // in double: absolute log times lose ms in float32
  }
  at::Tensor ts = at::tensor(relative, at::kDouble).to(at::kFloat).unsqueeze(0);
  return encode_at_batch(to_tensor(chunk).unsqueeze(0), ts, rate_tensor(fs, "encode_at"))
      .squeeze(0);
}

at::Tensor CatTokenizer::decode_batch(const at::Tensor& latents, const at::Tensor& fs,
                                      int64_t n) const {
  torch::NoGradGuard no_grad;
  TRAJCAT_CHECK(n >= 1, "decode: N must be at least 1, got {}", n);
  const c10::Device d = device();
  return from_model_units(
      model_->decode(nn::to_device(latents.to(at::kFloat), d), nn::to_device(fs, d), n), fs);
}

data::Array2f CatTokenizer::decode(const at::Tensor& latents, double fs, int64_t n) const {
  TRAJCAT_CHECK(latents.dim() == 2, "decode: latents should be [K, D_z], got {}",
                nn::shape_of(latents));
  c10::InferenceMode inference;  // the result leaves as an array
  return to_array(decode_batch(latents.unsqueeze(0), rate_tensor(fs, "decode"), n).squeeze(0));
}

at::Tensor CatTokenizer::decode_at_batch(const at::Tensor& latents, const at::Tensor& timestamps,
                                         const at::Tensor& fs) const {
  torch::NoGradGuard no_grad;
  const c10::Device d = device();
  return from_model_units(model_->decode_at(nn::to_device(latents.to(at::kFloat), d),
                                            nn::to_device(timestamps, d), nn::to_device(fs, d)),
                          fs);
}

data::Array2f CatTokenizer::decode_at(const at::Tensor& latents,
                                      const std::vector<double>& timestamps, double fs) const {
  TRAJCAT_CHECK(latents.dim() == 2, "decode_at: latents should be [K, D_z], got {}",
                nn::shape_of(latents));
  TRAJCAT_CHECK(!timestamps.empty(), "decode_at: no timestamps given");
  for (double t : timestamps) {
    TRAJCAT_CHECK(std::isfinite(t), "decode_at: timestamp {} is not finite", t);
  }
  c10::InferenceMode inference;  // the result leaves as an array
  at::Tensor ts = at::tensor(timestamps, at::kDouble).to(at::kFloat).unsqueeze(0);
  return to_array(
      decode_at_batch(latents.unsqueeze(0), ts, rate_tensor(fs, "decode_at")).squeeze(0));
}

}  // namespace trajcat::codec
