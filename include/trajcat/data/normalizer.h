#pragma once
/// Per-dimension action normalization (DESIGN.md §4). The statistics are plain JSON so they can
/// travel inside every checkpoint (to_json / from_json) or beside it (save / load).
///
/// Modes, per action dimension d:
/// - quantile: y = 2 (x − low_d) / (high_d − low_d) − 1, where low_d / high_d are the
///   low_quantile / high_quantile (default 0.01 / 0.99) quantiles of the fitted values. By
///   default the map is purely affine (NormalizerOptions::clip = false): values outside the
///   training range map beyond ±1 and come back exactly (up to float rounding), so no codec or
///   policy target silently truncates a motion larger than its demonstrations. With clip = true
///   (what checkpoints written before this default recorded) y is clipped to [−1, 1] on the way
///   in and on the way out, and values outside [low_d, high_d] come back clipped to that range.
///   A dimension whose range high_d − low_d ≤ epsilon is constant: it maps to 0 and denormalizes
///   to (low_d + high_d) / 2.
/// - mean_std: y = (x − mean_d) / max(std_d, epsilon), not clipped; std is the population
///   standard deviation (divides by the count).
///
/// Quantiles use linear interpolation between order statistics, numpy's default ("linear"):
/// with n sorted values v_0 ≤ … ≤ v_{n−1} and h = (n − 1) q, the quantile is
/// v_⌊h⌋ + (h − ⌊h⌋)(v_⌊h⌋+1 − v_⌊h⌋). It is computed with std::nth_element (O(n) per dim).
///
/// Padding note: normalize chunks after extracting them (ChunkSampler pads in raw units, e.g.
/// zeros for delta dims), so padded values stay what the raw convention says before scaling.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "trajcat/data/array.h"
#include "trajcat/data/episode.h"

namespace trajcat::data {

enum class NormMode { kQuantile, kMeanStd };

const char* to_string(NormMode mode);
/// Parses "quantile" | "mean_std"; throws trajcat::Error otherwise.
NormMode parse_norm_mode(const std::string& text);

/// Settings of a fit; serialized with the statistics.
struct NormalizerOptions {
  NormMode mode = NormMode::kQuantile;
  double low_quantile = 0.01;   ///< in [0, 1), < high_quantile
  double high_quantile = 0.99;  ///< in (0, 1]
  double epsilon = 1e-6;        ///< constant-range threshold (quantile) and std floor (mean_std)
  /// quantile: clip to [−1, 1] on normalize and denormalize. Off (the default for every new
  /// fit: CAT, VQ, policy targets, baseline codecs), the affine map alone, so values beyond the
  /// fitted range survive a round trip. JSON without the field (written before the field
  /// existed, when every fit clipped) reads as true, so old checkpoints behave as they were
  /// trained.
  bool clip = false;
};

/// q-quantile of `values` (numpy "linear" interpolation). Reorders `values`. Throws
/// trajcat::Error when empty or q is outside [0, 1].
double quantile(std::vector<float>& values, double q);

class Normalizer {
 public:
  Normalizer() = default;

  /// Fits per-dimension statistics over every action frame of every episode. Throws
  /// trajcat::Error when there are no frames, dimensions disagree, a value is NaN/Inf (episode,
  /// step and dim named) or the options are invalid.
  static Normalizer fit(const Dataset& dataset, const NormalizerOptions& options = {});
  /// Same over arbitrary [T_i, D] arrays (all with the same D).
  static Normalizer fit(const std::vector<const Array2f*>& arrays,
                        const NormalizerOptions& options = {});

  /// In place on an [R, D] array; throws trajcat::Error when D differs from dim().
  void normalize(Array2f& values) const;
  void denormalize(Array2f& values) const;
  /// In place on `rows` contiguous rows of dim() floats (e.g. a ChunkBatch buffer [B·N, D]).
  void normalize(float* values, int64_t rows) const;
  void denormalize(float* values, int64_t rows) const;

  /// Per-dimension slope of the affine map y = (x − offset_d) · scale_d (without any clip):
  /// quantile 2 / (high_d − low_d) (0 for a constant dimension), mean_std 1 / max(std_d, ε).
  /// Error metrics use it to express data-unit errors in normalized units: NMSE against the
  /// recorded actions is mean(((x̂ − x) · scale_d)²), whatever the clip setting.
  std::vector<double> scale() const;
  /// The same statistics with another clip setting (e.g. the unclipped target of a metric).
  Normalizer with_clip(bool clip) const;

  /// {"format": "trajcat.normalizer", "version": 1, "mode", "low_quantile", "high_quantile",
  ///  "epsilon", "dim", "count", "low", "high", "mean", "std"} (arrays of dim numbers).
  nlohmann::json to_json() const;
  /// Validates every field (presence, type, array lengths, finiteness, low ≤ high, std ≥ 0) and
  /// throws trajcat::Error naming the field on any problem.
  static Normalizer from_json(const nlohmann::json& json);
  /// Writes to_json() atomically; load() names the path in any error.
  void save(const std::string& path) const;
  static Normalizer load(const std::string& path);

  const NormalizerOptions& options() const { return options_; }
  NormMode mode() const { return options_.mode; }
  int64_t dim() const { return static_cast<int64_t>(low_.size()); }
  int64_t count() const { return count_; }                 ///< frames the statistics were fitted on
  const std::vector<double>& low() const { return low_; }  ///< [D] low quantile
  const std::vector<double>& high() const { return high_; }   ///< [D] high quantile
  const std::vector<double>& mean() const { return mean_; }   ///< [D]
  const std::vector<double>& stddev() const { return std_; }  ///< [D] population std

 private:
  void check_dim(int64_t cols, const char* what) const;

  NormalizerOptions options_;
  int64_t count_ = 0;
  std::vector<double> low_, high_, mean_, std_;
};

}  // namespace trajcat::data
