#pragma once
/// Training chunks (DESIGN.md §3, §4): fixed-length windows of actions cut from episodes.
///
/// A window starts at every step of every episode, so a dataset with F frames has F windows,
/// numbered episode by episode, start by start (window i of episode e starting at s is
/// i = Σ_{e'<e} T_e' + s). The chunk length N is fixed per episode rate:
/// N = round(fs · window_s) (half away from zero), or ChunkSpec::chunk_size for every rate.
/// Steps past the episode end are padding with mask 0: absolute and gripper dims repeat the
/// episode's last step, delta dims are 0. Padding is in the units of the episode's actions; to
/// train on normalized data, normalize after extraction (Normalizer::normalize on
/// Chunk::actions or ChunkBatch::actions), so padded delta steps are raw zeros scaled like any
/// other value. A chunk never mixes rates: it comes from one episode.
/// Windows cut from a timestamped episode (Episode::timestamps) carry the times of their steps
/// relative to the window's first step (Chunk::times; padded steps continue at the nominal step
/// 1 / fs), so a codec can encode them at their actual times; other windows leave times empty
/// (step t at t / fs).

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "trajcat/data/array.h"
#include "trajcat/data/episode.h"

namespace trajcat::data {

/// Chunk length rule.
struct ChunkSpec {
  double window_s = 1.0;              ///< real-time window (seconds); used without chunk_size
  std::optional<int64_t> chunk_size;  ///< fixed N for every rate; overrides window_s

  /// N at `fs` Hz. Throws trajcat::Error when chunk_size < 1, window_s is not positive and
  /// finite, or round(fs · window_s) < 1.
  int64_t steps_at(double fs) const;
};

/// One window of one episode.
struct Chunk {
  Array2f actions;            ///< [N, D] float32, padded past the episode end
  std::vector<uint8_t> mask;  ///< [N]: 1 = real step, 0 = padding
  double fs = 0.0;            ///< rate of the episode (Hz); step t is at time t / fs
  int64_t episode = 0;        ///< index into Dataset::episodes
  int64_t start = 0;          ///< first step in the episode
  /// [N] seconds after the window's first step when the episode has timestamps, else empty
  std::vector<double> times;

  int64_t steps() const { return actions.rows; }
  int64_t num_valid() const;  ///< number of mask-1 steps
};

/// Cuts the window of `episode` starting at `start` (0 ≤ start < T) with `steps` rows.
/// Chunk::episode is left 0 (the caller knows the dataset position; ChunkSampler sets it).
/// Throws trajcat::Error naming the episode when start or steps is out of range.
Chunk extract_chunk(const Episode& episode, int64_t start, int64_t steps);

/// Chunks of equal N stacked contiguously, ready for conversion to tensors.
struct ChunkBatch {
  int64_t batch = 0;             ///< B
  int64_t steps = 0;             ///< N
  int64_t dim = 0;               ///< D
  std::vector<float> actions;    ///< [B, N, D] row-major
  std::vector<uint8_t> mask;     ///< [B, N]
  std::vector<float> fs;         ///< [B] Hz
  std::vector<int64_t> episode;  ///< [B]
  std::vector<int64_t> start;    ///< [B]
  /// [B, N] seconds after each window's first step when some chunk has times (the others get
  /// t / fs), else empty: every step at t / fs
  std::vector<float> times;
};

/// Stacks `chunks`. Throws trajcat::Error when empty or when N or D differ (index named).
ChunkBatch make_batch(const std::vector<Chunk>& chunks);

/// Per element of `groups` ([E] ids ≥ 0), 1 / (the sum of `amount` over its group), so that
/// every group's elements weigh 1 in all. Throws trajcat::Error (naming `what`) when the sizes
/// differ, an id is negative or a group's amount is not positive.
std::vector<double> balanced_weights(const std::vector<int64_t>& groups,
                                     const std::vector<double>& amount, const std::string& what);

/// Enumerates every window of a dataset and samples reproducible random batches.
///
/// sample()/sample_indices() draw a batch whose chunks all share one N: a group of windows with
/// equal N is picked with probability proportional to its number of windows, then the batch is
/// drawn uniformly with replacement inside it. Each drawn window is therefore uniform over all
/// windows of the dataset; with one rate (or a fixed chunk_size) this is plain uniform sampling.
/// With `balance_groups` ([E] a group id per episode, e.g. the file it came from), every group
/// gets an equal share of the windows instead: a window of group g is drawn with probability
/// ∝ 1 / (windows of g), the same for every window of g, so a file of short or few episodes is
/// seen as often as a large one; the batch's N is then picked by its share of that weight.
/// The draws use std::mt19937_64 with a platform-independent integer mapping, so a seed gives
/// the same batches everywhere; state() / set_state() save and restore the generator exactly
/// for checkpoint resume.
class ChunkSampler {
 public:
  /// Takes the dataset (copy or move it in). Throws trajcat::Error when it has no episodes, an
  /// episode is invalid (Episode::validate, rate required), dimensions disagree, or the spec
  /// gives N < 1 at some episode's rate (episode named), or `balance_groups` is neither empty
  /// nor one non-negative id per episode.
  explicit ChunkSampler(Dataset dataset, ChunkSpec spec = {}, uint64_t seed = 0,
                        const std::vector<int64_t>& balance_groups = {});

  int64_t size() const { return offsets_.back(); }  ///< number of windows (= frames)
  /// Chunk for window i in [0, size()); deterministic, for evaluation.
  Chunk chunk_at(int64_t i) const;
  /// (episode, start) of window i.
  std::pair<int64_t, int64_t> window(int64_t i) const;
  /// N of the episode's rate.
  int64_t steps_of_episode(int64_t episode) const { return steps_[static_cast<size_t>(episode)]; }

  /// `batch_size` window indices (see class comment); advances the generator.
  std::vector<int64_t> sample_indices(int64_t batch_size);
  std::vector<Chunk> sample(int64_t batch_size);
  ChunkBatch sample_batch(int64_t batch_size) { return make_batch(sample(batch_size)); }

  /// Generator state as text (std::mt19937_64 stream format); set_state() throws trajcat::Error
  /// on malformed text.
  std::string state() const;
  void set_state(const std::string& state);

  const Dataset& dataset() const { return dataset_; }
  const ChunkSpec& spec() const { return spec_; }

 private:
  struct Group {
    int64_t steps = 0;              ///< N shared by the group
    std::vector<int64_t> episodes;  ///< member episodes
    std::vector<int64_t> offsets;   ///< window prefix sums over members, size + 1
    /// With balance groups: prefix sums over members of (windows × window weight), size + 1
    std::vector<double> weighted;
  };

  uint64_t uniform_below(uint64_t n);
  double uniform01();  ///< [0, 1), 53 bits
  void balance(const std::vector<int64_t>& balance_groups);
  const Group& pick_group();
  int64_t pick_window(const Group& group);

  Dataset dataset_;
  ChunkSpec spec_;
  std::vector<int64_t> steps_;    ///< [E] N per episode
  std::vector<int64_t> offsets_;  ///< [E + 1] window prefix sums
  std::vector<Group> groups_;     ///< by ascending N
  std::mt19937_64 rng_;
};

}  // namespace trajcat::data
