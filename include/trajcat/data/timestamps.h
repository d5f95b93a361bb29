#pragma once
/// Per-step timestamps of an Episode (DESIGN.md §4 "Timestamps"): real logs jitter (a 1 kHz
/// teleoperation log has steps from 0.2 to 4 ms), so an episode may carry the time of every step.
///
/// Conventions shared by every reader, resample() and the CAT encoder:
/// - Episode::timestamps is empty (step t at t / fs) or holds T float64 seconds, finite and
///   strictly increasing; only differences matter (the first value may be any offset).
/// - Readers keep the timestamps only when they are irregular: some step differs from the
///   nominal step 1 / fs by more than kUniformTolerance (relative). Regular timestamps say nothing
///   fs does not, and dropping them keeps uniform files loading exactly as before.
/// - The nominal rate fs of an irregular episode is its mean rate (T − 1) / (t_{T−1} − t_0),
///   snapped to a whole number of Hz when within 1e-4 (relative): so T / fs is the episode's
///   duration and a window of round(fs · window_s) steps spans window_s seconds on average.
///   Where the source records a rate (LeRobot fps, an HDF5 fs attribute), that rate is used.

#include <cstdint>
#include <string>
#include <vector>

namespace trajcat::data {

/// Steps within this relative distance of 1 / fs count as regular.
constexpr double kUniformTolerance = 0.01;

/// Step statistics of a timestamp vector with at least two entries (seconds).
struct StepStats {
  int64_t steps = 0;  ///< T − 1
  double min = 0.0;   ///< shortest step
  double max = 0.0;   ///< longest step
  double mean = 0.0;  ///< (t_{T−1} − t_0) / (T − 1)
  double median = 0.0;
};

/// Throws trajcat::Error (message starts with `where`) unless `timestamps` holds `frames`
/// finite, strictly increasing values; the first bad step is named with its value and the
/// previous one.
void check_timestamps(const std::vector<double>& timestamps, int64_t frames,
                      const std::string& where);

/// Step statistics; throws trajcat::Error when fewer than two timestamps are given.
StepStats step_stats(const std::vector<double>& timestamps);

/// True when every step is within kUniformTolerance of 1 / fs (always true for T < 2).
bool is_regular(const std::vector<double>& timestamps, double fs);

/// The nominal rate of irregular timestamps (see the file comment): mean rate, snapped to a
/// whole Hz within 1e-4. Throws trajcat::Error for fewer than two timestamps.
double nominal_rate(const std::vector<double>& timestamps);

/// The rate timestamps imply on their own (sources that record no rate): 1 / median step when
/// every step is within kUniformTolerance of the median, else nominal_rate(); snapped to a
/// whole Hz within 1e-4 either way. Throws trajcat::Error for fewer than two timestamps.
double rate_from_timestamps(const std::vector<double>& timestamps);

/// Times of `count` steps starting at step `start` relative to step `start`, in seconds; steps
/// at or past the end of `timestamps` continue at the nominal step 1 / fs after the last one.
/// An empty `timestamps` gives (t − start) / fs. Requires 0 ≤ start < T (or start ≥ 0 when empty).
std::vector<double> relative_times(const std::vector<double>& timestamps, double fs, int64_t start,
                                   int64_t count);

}  // namespace trajcat::data
