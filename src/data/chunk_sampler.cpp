#include "trajcat/data/chunk_sampler.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "trajcat/core/error.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {

int64_t ChunkSpec::steps_at(double fs) const {
  if (chunk_size) {
    TRAJCAT_CHECK(*chunk_size >= 1, "chunk spec: chunk size must be >= 1, got {}", *chunk_size);
    return *chunk_size;
  }
  TRAJCAT_CHECK(std::isfinite(window_s) && window_s > 0,
                "chunk spec: window must be a positive number of seconds, got {}", window_s);
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "chunk spec: rate must be positive Hz, got {}", fs);
  const int64_t n = std::llround(fs * window_s);
  TRAJCAT_CHECK(n >= 1, "chunk spec: window {} s at {} Hz gives round({}) = {} steps, need >= 1",
                window_s, fs, fs * window_s, n);
  return n;
}

int64_t Chunk::num_valid() const {
  return static_cast<int64_t>(std::count(mask.begin(), mask.end(), uint8_t{1}));
}

Chunk extract_chunk(const Episode& episode, int64_t start, int64_t steps) {
  const int64_t T = episode.num_frames();
  const int64_t D = episode.action_dim();
  TRAJCAT_CHECK(start >= 0 && start < T, "{}: chunk start {} outside [0, {})", episode.where(),
                start, T);
  TRAJCAT_CHECK(steps >= 1, "{}: chunk of {} steps, need >= 1", episode.where(), steps);
  Chunk c;
  c.fs = episode.fs;
  c.start = start;
  if (episode.has_timestamps()) {
    c.times = relative_times(episode.timestamps, episode.fs, start, steps);
  }
  c.actions = Array2f(steps, D);
  c.mask.assign(static_cast<size_t>(steps), 0);
  const int64_t real = std::min(steps, T - start);
  std::copy(episode.actions.row(start), episode.actions.row(start) + real * D, c.actions.row(0));
  std::fill(c.mask.begin(), c.mask.begin() + real, uint8_t{1});
  const float* last = episode.actions.row(T - 1);
  for (int64_t t = real; t < steps; ++t) {
    for (int64_t d = 0; d < D; ++d) {
      c.actions.at(t, d) = episode.kind(d) == ActionKind::kDelta ? 0.0f : last[d];
    }
  }
  return c;
}

ChunkBatch make_batch(const std::vector<Chunk>& chunks) {
  TRAJCAT_CHECK(!chunks.empty(), "make_batch: no chunks");
  ChunkBatch b;
  b.batch = static_cast<int64_t>(chunks.size());
  b.steps = chunks.front().steps();
  b.dim = chunks.front().actions.cols;
  b.actions.reserve(static_cast<size_t>(b.batch * b.steps * b.dim));
  b.mask.reserve(static_cast<size_t>(b.batch * b.steps));
  for (size_t i = 0; i < chunks.size(); ++i) {
    const Chunk& c = chunks[i];
    TRAJCAT_CHECK(c.steps() == b.steps && c.actions.cols == b.dim,
                  "make_batch: chunk {} is {}x{}, expected {}x{} like chunk 0 (batch chunks "
                  "must share N and D)",
                  i, c.steps(), c.actions.cols, b.steps, b.dim);
    TRAJCAT_CHECK(static_cast<int64_t>(c.mask.size()) == c.steps(),
                  "make_batch: chunk {} mask has {} entries for {} steps", i, c.mask.size(),
                  c.steps());
    TRAJCAT_CHECK(c.times.empty() || static_cast<int64_t>(c.times.size()) == c.steps(),
                  "make_batch: chunk {} has {} times for {} steps", i, c.times.size(), c.steps());
    b.actions.insert(b.actions.end(), c.actions.values.begin(), c.actions.values.end());
    b.mask.insert(b.mask.end(), c.mask.begin(), c.mask.end());
    b.fs.push_back(static_cast<float>(c.fs));
    b.episode.push_back(c.episode);
    b.start.push_back(c.start);
  }
  const bool timed =
      std::any_of(chunks.begin(), chunks.end(), [](const Chunk& c) { return !c.times.empty(); });
  if (timed) {
    b.times.reserve(static_cast<size_t>(b.batch * b.steps));
    for (const Chunk& c : chunks) {
      for (int64_t t = 0; t < b.steps; ++t) {
        b.times.push_back(static_cast<float>(c.times.empty() ? static_cast<double>(t) / c.fs
                                                             : c.times[static_cast<size_t>(t)]));
      }
    }
  }
  return b;
}

ChunkSampler::ChunkSampler(Dataset dataset, ChunkSpec spec, uint64_t seed,
                           const std::vector<int64_t>& balance_groups)
    : dataset_(std::move(dataset)), spec_(std::move(spec)), rng_(seed) {
  TRAJCAT_CHECK(!dataset_.episodes.empty(), "chunk sampler: {}: dataset has no episodes",
                dataset_.source.empty() ? std::string("<memory>") : dataset_.source);
  dataset_.validate(/*require_rate=*/true, /*check_finite=*/true);
  offsets_.push_back(0);
  for (const Episode& e : dataset_.episodes) {
    int64_t n = 0;
    try {
      n = spec_.steps_at(e.fs);
    } catch (const Error& err) {
      fail("chunk sampler: {}: {}", e.where(), err.what());
    }
    steps_.push_back(n);
    offsets_.push_back(offsets_.back() + e.num_frames());
    auto it =
        std::find_if(groups_.begin(), groups_.end(), [&](const Group& g) { return g.steps == n; });
    if (it == groups_.end()) {
      groups_.push_back(Group{n, {}, {0}, {}});
      it = groups_.end() - 1;
    }
    it->episodes.push_back(static_cast<int64_t>(steps_.size() - 1));
    it->offsets.push_back(it->offsets.back() + e.num_frames());
  }
  std::sort(groups_.begin(), groups_.end(),
            [](const Group& a, const Group& b) { return a.steps < b.steps; });
  if (!balance_groups.empty()) balance(balance_groups);
}

std::vector<double> balanced_weights(const std::vector<int64_t>& groups,
                                     const std::vector<double>& amount, const std::string& what) {
  TRAJCAT_CHECK(groups.size() == amount.size(), "{}: {} balance groups for {} episodes", what,
                groups.size(), amount.size());
  std::vector<double> total;
  for (size_t i = 0; i < groups.size(); ++i) {
    TRAJCAT_CHECK(groups[i] >= 0, "{}: episode {} has balance group {} (must be >= 0)", what, i,
                  groups[i]);
    const size_t g = static_cast<size_t>(groups[i]);
    if (g >= total.size()) total.resize(g + 1, 0.0);
    total[g] += amount[i];
  }
  std::vector<double> weights;
  for (size_t i = 0; i < groups.size(); ++i) {
    const double t = total[static_cast<size_t>(groups[i])];
    TRAJCAT_CHECK(t > 0 && std::isfinite(t), "{}: balance group {} has nothing to sample", what,
                  groups[i]);
    weights.push_back(1.0 / t);
  }
  return weights;
}

void ChunkSampler::balance(const std::vector<int64_t>& balance_groups) {
  std::vector<double> frames;
  for (const Episode& e : dataset_.episodes) frames.push_back(static_cast<double>(e.num_frames()));
  const std::vector<double> w = balanced_weights(balance_groups, frames, "chunk sampler");
  for (Group& g : groups_) {
    g.weighted = {0.0};
    for (int64_t e : g.episodes) {
      const size_t i = static_cast<size_t>(e);
      g.weighted.push_back(g.weighted.back() + frames[i] * w[i]);
    }
  }
}

std::pair<int64_t, int64_t> ChunkSampler::window(int64_t i) const {
  TRAJCAT_CHECK(i >= 0 && i < size(), "chunk sampler: window {} outside [0, {})", i, size());
  auto it = std::upper_bound(offsets_.begin(), offsets_.end(), i);
  const int64_t e = static_cast<int64_t>(it - offsets_.begin()) - 1;
  return {e, i - offsets_[static_cast<size_t>(e)]};
}

Chunk ChunkSampler::chunk_at(int64_t i) const {
  auto [e, start] = window(i);
  Chunk c = extract_chunk(dataset_.episodes[static_cast<size_t>(e)], start,
                          steps_[static_cast<size_t>(e)]);
  c.episode = e;
  return c;
}

uint64_t ChunkSampler::uniform_below(uint64_t n) {
  // Rejection sampling: accept x >= 2^64 mod n, so x % n is exactly uniform.
  const uint64_t threshold = (0 - n) % n;
  uint64_t x = rng_();
  while (x < threshold) x = rng_();
  return x % n;
}

double ChunkSampler::uniform01() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

/// The group of this batch: by its number of windows, or with balance groups by its weight.
const ChunkSampler::Group& ChunkSampler::pick_group() {
  if (groups_.size() == 1) return groups_.front();
  if (groups_.front().weighted.empty()) {
    const int64_t pick = static_cast<int64_t>(uniform_below(static_cast<uint64_t>(size())));
    const int64_t n = steps_[static_cast<size_t>(window(pick).first)];
    for (const Group& g : groups_) {
      if (g.steps == n) return g;
    }
  }
  double total = 0.0;
  for (const Group& g : groups_) total += g.weighted.back();
  double pick = uniform01() * total;
  for (const Group& g : groups_) {
    if (pick < g.weighted.back()) return g;
    pick -= g.weighted.back();
  }
  return groups_.back();  // rounding at the top end
}

/// One window of `group`, as an index into the whole dataset.
int64_t ChunkSampler::pick_window(const Group& group) {
  size_t member = 0;
  int64_t start = 0;
  if (group.weighted.empty()) {
    const int64_t j =
        static_cast<int64_t>(uniform_below(static_cast<uint64_t>(group.offsets.back())));
    auto it = std::upper_bound(group.offsets.begin(), group.offsets.end(), j);
    member = static_cast<size_t>(it - group.offsets.begin()) - 1;
    start = j - group.offsets[member];
  } else {
    const double u = uniform01() * group.weighted.back();
    auto it = std::upper_bound(group.weighted.begin(), group.weighted.end(), u);
    member =
        std::min(static_cast<size_t>(it - group.weighted.begin()) - 1, group.episodes.size() - 1);
    const int64_t frames = group.offsets[member + 1] - group.offsets[member];
    start = static_cast<int64_t>(uniform_below(static_cast<uint64_t>(frames)));
  }
  return offsets_[static_cast<size_t>(group.episodes[member])] + start;
}

std::vector<int64_t> ChunkSampler::sample_indices(int64_t batch_size) {
  TRAJCAT_CHECK(batch_size >= 1, "chunk sampler: batch size must be >= 1, got {}", batch_size);
  const Group& group = pick_group();
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(batch_size));
  for (int64_t b = 0; b < batch_size; ++b) out.push_back(pick_window(group));
  return out;
}

std::vector<Chunk> ChunkSampler::sample(int64_t batch_size) {
  std::vector<Chunk> out;
  for (int64_t i : sample_indices(batch_size)) out.push_back(chunk_at(i));
  return out;
}

std::string ChunkSampler::state() const {
  std::ostringstream out;
  out << rng_;
  return out.str();
}

void ChunkSampler::set_state(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 restored;
  in >> restored;
  TRAJCAT_CHECK(!in.fail(), "chunk sampler: malformed generator state ({} characters)",
                state.size());
  in >> std::ws;
  TRAJCAT_CHECK(in.eof(), "chunk sampler: trailing text after generator state");
  rng_ = restored;
}

}  // namespace trajcat::data
