#pragma once
/// Resampling an episode to another control rate (DESIGN.md §4).
///
/// Time grid. Source step t (0-based) sits at time t / fs seconds. The output keeps the same time
/// span [0, (T-1)/fs]: it has M = floor((T-1) · target_fs / fs + 1e-9) + 1 rows, row k at time
/// k / target_fs. A source position u = k · fs / target_fs (in source steps) that lies within
/// 1e-9 (relative) of an integer is snapped onto it, so grid points shared by both rates hit the
/// source knots exactly.
///
/// Per action kind (Episode::kind):
/// - absolute: linear interpolation between the two neighbouring source steps (the last step's
///   value at and beyond t = T-1). Exact on piecewise-linear signals whose knots lie on the source
///   grid.
/// - gripper: zero-order hold: the value of the latest source step at or before the output time,
///   so outputs are always source values and a switch at source step s appears at the first
///   output time ≥ s / fs.
/// - delta: a_t is the motion over [t/fs, (t+1)/fs], at constant velocity within the step. The
///   integrated position P(t/fs) = Σ_{s<t} a_s (P(0) = 0) is piecewise linear on the T+1 knots
///   0..T/fs. The output is b_k = P(τ_{k+1}) − P(τ_k) with τ_k = k / target_fs for k < M and
///   τ_M = T / fs (the episode end): P is preserved at every output time, and the last output
///   step carries the remaining motion up to the episode end, so Σ_k b_k = Σ_t a_t exactly up to
///   float rounding (accumulation is in double).
/// - observation streams: linear, like absolute actions.
///
/// Timestamped episodes (Episode::timestamps, irregular logs): source step t sits at
/// τ_t = timestamps[t] − timestamps[0] instead of t / fs, and everything above holds with τ_t in
/// place of t / fs: M = floor(τ_{T−1} · target_fs + 1e-9) + 1 rows at k / target_fs; absolute
/// dims interpolate linearly in time between the neighbouring steps, gripper dims hold the
/// latest step at or before the time, delta dims integrate P on the knots τ_0..τ_{T−1} and
/// τ_T = τ_{T−1} + 1 / fs (the last step lasts one nominal step), interpolate and re-difference,
/// so the trajectory and Σ_t a_t are preserved. Output times within 1e-9 s of a source time
/// snap onto it. The output has no timestamps (it is uniform at target_fs), even when
/// target_fs == fs: resample(e, e.fs) puts an irregular log on its nominal grid.
///
/// Same rate (target_fs == fs) without timestamps returns an exact copy. Everything else (kinds,
/// names, task, source, index, metadata) is copied; fs becomes target_fs.

#include "trajcat/data/episode.h"

namespace trajcat::data {

/// Resamples one episode to `target_fs` Hz. Throws trajcat::Error when target_fs is not a
/// positive finite number (the value is named) or the episode's own rate is not (the episode is
/// named via Episode::where()), or the episode is structurally invalid (Episode::validate).
Episode resample(const Episode& episode, double target_fs);

/// Resamples every episode of `dataset` to `target_fs` Hz; format and source are kept.
Dataset resample(const Dataset& dataset, double target_fs);

/// Number of output rows resample() produces for `num_frames` source steps at `fs` Hz.
int64_t resampled_length(int64_t num_frames, double fs, double target_fs);
/// Number of output rows resample(episode, target_fs) produces (timestamps respected).
int64_t resampled_length(const Episode& episode, double target_fs);

}  // namespace trajcat::data
