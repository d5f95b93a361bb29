#pragma once
/// Resampling one window of an episode to another rate, without touching the rest of the episode
/// (the on-the-fly resampler of continuous-rate training, data/rate_range_sampler.h).
///
/// Output row k (0 ≤ k < steps) sits at time τ_k = t0 + k / target_fs seconds of the episode
/// (source step t at t / fs). Rows with τ_k ≤ (T − 1) / fs (within 1e-9 relative) are real
/// (mask 1); the rest are padding in the conventions of data/chunk_sampler.h (absolute and
/// gripper dims repeat the episode's last step, delta dims are 0, mask 0). Per action kind, the
/// rules of data/resample.h, evaluated only on the source steps the window covers:
/// - absolute: linear interpolation between the neighbouring source steps;
/// - gripper: zero-order hold (the latest source step at or before τ_k);
/// - delta: integrate, interpolate, difference: with P the integrated position (piecewise linear
///   on the knots 0..T / fs), b_k = P(τ_{k+1}) − P(τ_k); the last real row of a window that
///   reaches the episode end carries the motion up to the episode end T / fs, as resample() does,
///   so Σ_k b_k = P(min(t0 + steps / target_fs, T / fs)) − P(t0) (in double, then float).
/// A window whose start t0 is a multiple of 1 / target_fs gives exactly the rows of
/// resample(episode, target_fs) from step t0 · target_fs on (same grid snapping).
/// Cost: O(steps + covered source steps) per window, whatever the episode length.

#include <cstdint>

#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/episode.h"

namespace trajcat::data {

/// The window of `steps` rows at `target_fs` Hz starting at `t0` seconds. Chunk::start is the
/// source step at or before t0 and Chunk::episode is left 0. Throws trajcat::Error (episode
/// named) when target_fs or the episode's rate is not a positive finite number, steps < 1, or
/// t0 lies outside [0, (T − 1) / fs].
Chunk resample_window(const Episode& episode, double t0, double target_fs, int64_t steps);

}  // namespace trajcat::data
