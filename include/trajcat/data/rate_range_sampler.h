#pragma once
/// Continuous-rate training windows (`train-tokenizer --fs-range LO:HI`): every window gets its
/// own control rate, drawn log-uniformly from [low, high] Hz, and is resampled on the fly from
/// the episode at its native rate (data/window_resample.h: absolute linear, gripper hold, delta
/// integrate-interpolate-difference), so any rate of the range is trained on, not a few fixed
/// ones, and only the window is ever resampled.
///
/// One draw: the rate fs = low · (high / low)^u with u uniform in [0, 1); an episode with
/// probability proportional to its duration T / fs_e; a start time uniform in [0, (T − 1) / fs_e]
/// (continuous, so windows also start between source steps); N = round(fs · window_s) rows
/// (the ChunkSpec rule). A batch stacks B windows padded to the largest N among them (mask 0,
/// padding conventions of data/chunk_sampler.h); with `per_batch`, one rate is drawn per batch
/// instead (no padding: cheaper per step, fewer rates per step). With `balance_groups` ([E] a
/// group id per episode, e.g. the file it came from), each group gets an equal share of the
/// draws: episode e of group g with probability ∝ (T_e / fs_e) / (duration of g).
/// All draws come from one std::mt19937_64 with platform-independent mappings (53-bit doubles),
/// so a seed gives the same batches everywhere; state() / set_state() save and restore it for
/// checkpoint resume.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/episode.h"

namespace trajcat::data {

struct RateRange {
  double low = 0.0;   ///< Hz, > 0
  double high = 0.0;  ///< Hz, ≥ low
  bool empty() const { return low <= 0.0 && high <= 0.0; }
  /// Throws trajcat::Error unless 0 < low ≤ high, both finite.
  void validate() const;
  /// "LO:HI" (e.g. "8:64"); throws trajcat::Error naming `flag` on anything else.
  static RateRange parse(const std::string& text, const std::string& flag = "--fs-range");
};

class RateRangeSampler {
 public:
  /// Takes the dataset (episodes at their native rates). Throws trajcat::Error when it has no
  /// episodes, an episode is invalid (rate required, finite values), dimensions or action kinds
  /// disagree, the range is invalid, window_s is not positive, or `balance_groups` is neither
  /// empty nor one non-negative id per episode.
  RateRangeSampler(Dataset dataset, double window_s, RateRange range, bool per_batch = false,
                   uint64_t seed = 0, const std::vector<int64_t>& balance_groups = {});

  /// A log-uniform rate in [low, high]; advances the generator.
  double draw_rate();
  /// One window at `fs` (see the top); advances the generator. Chunk::episode is set.
  Chunk draw_window(double fs);
  /// B windows (each its own rate, or one rate with per_batch), padded to the largest N.
  ChunkBatch sample_batch(int64_t batch_size);
  /// The same B windows unpadded (what sample_batch stacks); advances the generator alike.
  std::vector<Chunk> sample_chunks(int64_t batch_size);

  std::string state() const;
  void set_state(const std::string& state);

  const Dataset& dataset() const { return dataset_; }
  const RateRange& range() const { return range_; }
  double window_s() const { return window_s_; }
  int64_t steps_at(double fs) const;

 private:
  double uniform01();

  Dataset dataset_;
  double window_s_;
  RateRange range_;
  bool per_batch_;
  /// [E + 1] prefix sums of T_e / fs_e (with balance groups, each divided by its group's total)
  std::vector<double> cumulative_duration_;
  std::mt19937_64 rng_;
};

/// Pads `chunks` (any N, equal D) to the largest N with mask 0 (absolute/gripper: the chunk's
/// last row repeated; delta: 0; kinds from `kinds`, absolute when empty) and stacks them.
ChunkBatch make_padded_batch(const std::vector<Chunk>& chunks,
                             const std::vector<ActionKind>& kinds);

}  // namespace trajcat::data
