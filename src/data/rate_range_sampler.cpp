#include "trajcat/data/rate_range_sampler.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "trajcat/core/error.h"
#include "trajcat/data/window_resample.h"

namespace trajcat::data {

void RateRange::validate() const {
  TRAJCAT_CHECK(std::isfinite(low) && std::isfinite(high) && low > 0 && high >= low,
                "--fs-range {}:{}: expected 0 < LO <= HI (Hz)", low, high);
}

RateRange RateRange::parse(const std::string& text, const std::string& flag) {
  const size_t colon = text.find(':');
  TRAJCAT_CHECK(colon != std::string::npos, "{} '{}': expected LO:HI in Hz, e.g. 8:64", flag, text);
  RateRange r;
  try {
    size_t used_lo = 0, used_hi = 0;
    const std::string lo = text.substr(0, colon), hi = text.substr(colon + 1);
    r.low = std::stod(lo, &used_lo);
    r.high = std::stod(hi, &used_hi);
    TRAJCAT_CHECK(used_lo == lo.size() && used_hi == hi.size(), "trailing text");
  } catch (const std::exception&) {
    fail("{} '{}': expected LO:HI in Hz, e.g. 8:64", flag, text);
  }
  TRAJCAT_CHECK(std::isfinite(r.low) && std::isfinite(r.high) && r.low > 0 && r.high >= r.low,
                "{} '{}': expected 0 < LO <= HI (Hz)", flag, text);
  return r;
}

RateRangeSampler::RateRangeSampler(Dataset dataset, double window_s, RateRange range,
                                   bool per_batch, uint64_t seed,
                                   const std::vector<int64_t>& balance_groups)
    : dataset_(std::move(dataset)),
      window_s_(window_s),
      range_(range),
      per_batch_(per_batch),
      rng_(seed) {
  TRAJCAT_CHECK(!dataset_.episodes.empty(), "rate-range sampler: {}: dataset has no episodes",
                dataset_.source.empty() ? std::string("<memory>") : dataset_.source);
  range_.validate();
  TRAJCAT_CHECK(std::isfinite(window_s_) && window_s_ > 0,
                "rate-range sampler: window {} s must be positive", window_s_);
  dataset_.validate(/*require_rate=*/true, /*check_finite=*/true);
  const Episode& first = dataset_.episodes.front();
  std::vector<double> durations;
  for (const Episode& e : dataset_.episodes) {
    for (int64_t d = 0; d < e.action_dim(); ++d) {
      TRAJCAT_CHECK(e.kind(d) == first.kind(d),
                    "rate-range sampler: {}: dimension {} is {}, {} has {}", e.where(), d,
                    to_string(e.kind(d)), first.where(), to_string(first.kind(d)));
    }
    durations.push_back(static_cast<double>(e.num_frames()) / e.fs);
  }
  const std::vector<double> weights =
      balance_groups.empty() ? std::vector<double>(durations.size(), 1.0)
                             : balanced_weights(balance_groups, durations, "rate-range sampler");
  cumulative_duration_.push_back(0.0);
  for (size_t i = 0; i < durations.size(); ++i) {
    cumulative_duration_.push_back(cumulative_duration_.back() + durations[i] * weights[i]);
  }
  (void)steps_at(range_.low);  // the window must give at least one step everywhere
}

int64_t RateRangeSampler::steps_at(double fs) const {
  ChunkSpec spec;
  spec.window_s = window_s_;
  return spec.steps_at(fs);
}

double RateRangeSampler::uniform01() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

double RateRangeSampler::draw_rate() {
  if (range_.high == range_.low) {
    (void)rng_();  // the same number of draws whatever the range
    return range_.low;
  }
  const double fs = range_.low * std::pow(range_.high / range_.low, uniform01());
  return std::clamp(fs, range_.low, range_.high);
}

Chunk RateRangeSampler::draw_window(double fs) {
  const double total = cumulative_duration_.back();
  const double pick = uniform01() * total;
  auto it = std::upper_bound(cumulative_duration_.begin(), cumulative_duration_.end(), pick);
  const size_t e = std::min<size_t>(static_cast<size_t>(it - cumulative_duration_.begin()) - 1,
                                    dataset_.episodes.size() - 1);
  const Episode& episode = dataset_.episodes[e];
  const double t0 = uniform01() * static_cast<double>(episode.num_frames() - 1) / episode.fs;
  Chunk c = resample_window(episode, t0, fs, steps_at(fs));
  c.episode = static_cast<int64_t>(e);
  return c;
}

ChunkBatch RateRangeSampler::sample_batch(int64_t batch_size) {
  return make_padded_batch(sample_chunks(batch_size), dataset_.episodes.front().action_kinds);
}

std::vector<Chunk> RateRangeSampler::sample_chunks(int64_t batch_size) {
  TRAJCAT_CHECK(batch_size >= 1, "rate-range sampler: batch size must be >= 1, got {}", batch_size);
  std::vector<Chunk> chunks;
  chunks.reserve(static_cast<size_t>(batch_size));
  const double shared = per_batch_ ? draw_rate() : 0.0;
  for (int64_t b = 0; b < batch_size; ++b) {
    chunks.push_back(draw_window(per_batch_ ? shared : draw_rate()));
  }
  return chunks;
}

std::string RateRangeSampler::state() const {
  std::ostringstream out;
  out << rng_;
  return out.str();
}

void RateRangeSampler::set_state(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 restored;
  in >> restored;
  TRAJCAT_CHECK(!in.fail(), "rate-range sampler: malformed generator state ({} characters)",
                state.size());
  in >> std::ws;
  TRAJCAT_CHECK(in.eof(), "rate-range sampler: trailing text after generator state");
  rng_ = restored;
}

ChunkBatch make_padded_batch(const std::vector<Chunk>& chunks,
                             const std::vector<ActionKind>& kinds) {
  TRAJCAT_CHECK(!chunks.empty(), "make_padded_batch: no chunks");
  int64_t n = 0;
  for (const Chunk& c : chunks) n = std::max(n, c.steps());
  std::vector<Chunk> padded;
  padded.reserve(chunks.size());
  for (const Chunk& c : chunks) {
    if (c.steps() == n) {
      padded.push_back(c);
      continue;
    }
    Chunk p = c;
    const int64_t D = c.actions.cols;
    p.actions = Array2f(n, D);
    std::copy(c.actions.values.begin(), c.actions.values.end(), p.actions.values.begin());
    p.mask.resize(static_cast<size_t>(n), 0);
    for (int64_t t = c.steps(); t < n; ++t) {
      for (int64_t d = 0; d < D; ++d) {
        const bool delta = !kinds.empty() && kinds[static_cast<size_t>(d)] == ActionKind::kDelta;
        p.actions.at(t, d) = delta ? 0.0f : c.actions.at(c.steps() - 1, d);
      }
    }
    padded.push_back(std::move(p));
  }
  return make_batch(padded);
}

}  // namespace trajcat::data
