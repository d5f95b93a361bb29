#include "trajcat/codec/chunk_tensors.h"

#include <map>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/device.h"

namespace trajcat::codec {

ChunkTensors to_tensors(const data::ChunkBatch& batch, const data::Normalizer& normalizer,
                        const data::RateUnits& units) {
  TRAJCAT_CHECK(batch.batch >= 1, "empty chunk batch");
  ChunkTensors t;
  t.actions = at::from_blob(const_cast<float*>(batch.actions.data()),
                            {batch.batch, batch.steps, batch.dim}, at::kFloat)
                  .clone();
  units.chunks_to_rate_free(t.actions.data_ptr<float>(), batch.batch, batch.steps, batch.dim,
                            batch.fs.data());
  normalizer.normalize(t.actions.data_ptr<float>(), batch.batch * batch.steps);
  t.mask =
      at::from_blob(const_cast<uint8_t*>(batch.mask.data()), {batch.batch, batch.steps}, at::kByte)
          .to(at::kBool);
  t.fs = at::from_blob(const_cast<float*>(batch.fs.data()), {batch.batch}, at::kFloat).clone();
  if (!batch.times.empty()) {
    TRAJCAT_CHECK(static_cast<int64_t>(batch.times.size()) == batch.batch * batch.steps,
                  "chunk batch has {} times for {}x{} steps", batch.times.size(), batch.batch,
                  batch.steps);
    t.times = at::from_blob(const_cast<float*>(batch.times.data()), {batch.batch, batch.steps},
                            at::kFloat)
                  .clone();
  }
  return t;
}

ChunkTensors to_device(const ChunkTensors& t, const c10::Device& device) {
  return {nn::to_device(t.actions, device), nn::to_device(t.mask, device),
          nn::to_device(t.fs, device), nn::to_device(t.times, device)};
}

std::vector<data::ChunkBatch> evaluation_batches(const data::Dataset& dataset,
                                                 const data::ChunkSpec& spec, int64_t stride,
                                                 int64_t batch_size) {
  TRAJCAT_CHECK(stride >= 1, "evaluation stride must be at least 1, got {}", stride);
  TRAJCAT_CHECK(batch_size >= 1, "evaluation batch size must be at least 1, got {}", batch_size);
  std::map<int64_t, std::vector<data::Chunk>> by_steps;
  for (size_t e = 0; e < dataset.episodes.size(); ++e) {
    const data::Episode& episode = dataset.episodes[e];
    const int64_t n = spec.steps_at(episode.fs);
    const int64_t last_start = std::max<int64_t>(0, episode.num_frames() - n);
    for (int64_t start = 0; start <= last_start; start += stride) {
      data::Chunk c = data::extract_chunk(episode, start, n);
      c.episode = static_cast<int64_t>(e);
      by_steps[n].push_back(std::move(c));
    }
  }
  std::vector<data::ChunkBatch> batches;
  for (auto& [n, chunks] : by_steps) {
    for (size_t i = 0; i < chunks.size(); i += static_cast<size_t>(batch_size)) {
      size_t end = std::min(chunks.size(), i + static_cast<size_t>(batch_size));
      batches.push_back(data::make_batch(std::vector<data::Chunk>(
          chunks.begin() + static_cast<long>(i), chunks.begin() + static_cast<long>(end))));
    }
  }
  return batches;
}

}  // namespace trajcat::codec
