// CatModelImpl's cache of batch-1 decoder inputs (codec/cat_model.h, cached_decoder_inputs).
#include <ATen/ATen.h>

#include "trajcat/codec/cat_masks.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/nn/rotary.h"

namespace trajcat::codec {

std::vector<std::pair<const void*, int64_t>> CatModelImpl::decoder_input_weights() const {
  std::vector<std::pair<const void*, int64_t>> weights;
  const auto add = [&](const at::Tensor& t) { weights.emplace_back(t.data_ptr(), t._version()); };
  add(query_);
  if (!query_time_.is_empty()) {
    for (const auto& p : query_time_->parameters()) add(p);
  }
  if (!decoder_freq_.is_empty()) {
    for (const auto& p : decoder_freq_->parameters()) add(p);
  }
  if (!decoder_positions_.is_empty()) add(decoder_positions_->weight);
  return weights;
}

std::shared_ptr<const CatModelImpl::DecoderInputs> CatModelImpl::cached_decoder_inputs(
    int64_t n, const torch::Tensor& rate) {
  const double fs = rate.item<double>();
  std::vector<std::pair<const void*, int64_t>> weights = decoder_input_weights();
  {
    std::lock_guard<std::mutex> lock(decoder_cache_mutex_);
    const DecoderInputCache& c = decoder_cache_;
    if (c.inputs != nullptr && c.n == n && c.fs == fs && c.weights == weights) return c.inputs;
  }
  auto inputs = std::make_shared<DecoderInputs>(decoder_inputs(
      nn::step_seconds(n, rate), rate,
      decoder_step_mask(config_.num_latents, n, config_.decoder_mask, tensor_options())));
  if (inputs->rotary.defined()) {
    inputs->rotary.table = nn::rotary_table(inputs->rotary, config_.d_model / config_.heads,
                                            tensor_options().dtype().toScalarType());
  }
  std::lock_guard<std::mutex> lock(decoder_cache_mutex_);
  decoder_cache_ = DecoderInputCache{n, fs, std::move(weights), inputs};
  return inputs;
}

}  // namespace trajcat::codec
