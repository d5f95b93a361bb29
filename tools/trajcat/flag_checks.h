#pragma once
/// Validators that give every flag its physical meaning, checked by CLI11 as the command line
/// is parsed (before any work). A refused value becomes one line
/// "trajcat: error: --fs: 0 is not a rate in Hz: expected a finite number from 0.1 to 10000"
/// and exit status 1 (main.cpp turns every CLI11 error into that form).
///
/// Documented ranges (docs/cli.md):
///   rates          0.1 Hz – 10 kHz, finite
///   windows        0.01 s – 60 s
///   counts         ≥ 1 (steps, batch, episodes, stride, …), at most 10^9
///   threads/jobs   0 = all cores, else 1 – 1024
///   episode lists  non-empty, no index twice (data::EpisodeSelection)

#include <cstdint>
#include <string>

#include <CLI/CLI.hpp>

namespace trajcat::cli {

constexpr double kMinRateHz = 0.1;
constexpr double kMaxRateHz = 10000.0;
constexpr double kMinWindowS = 0.01;
constexpr double kMaxWindowS = 60.0;
constexpr int64_t kMaxCount = 1000000000;
constexpr int kMaxThreads = 1024;
constexpr int64_t kMaxChunkSteps = 100000;

/// A single rate in Hz.
CLI::Validator rate_hz();
/// A comma-separated list of rates ("10,16.7,25,50"), each a rate_hz(), none twice.
CLI::Validator rate_list();
/// A duration in seconds in [min_s, max_s].
CLI::Validator seconds(double min_s, double max_s);
/// An integer in [min, max].
CLI::Validator count(int64_t min = 1, int64_t max = kMaxCount);
/// 0 (all cores) or 1 – 1024.
CLI::Validator threads();
/// A finite real number in [min, max] (learning rates, weights, probabilities).
CLI::Validator real(double min, double max);
/// An episode selection "0-89", "0,3,7-9": not empty, no index twice.
CLI::Validator episode_list();
/// A comma-separated list of names: not empty, no empty item, none twice.
CLI::Validator name_list();

/// Checks a thread count given in code (0 = all cores) and returns the number to use.
int resolve_threads(int threads);

}  // namespace trajcat::cli

namespace trajcat::cli {

/// --overwrite: replace an existing output of another kind (never an input).
void add_overwrite_flag(CLI::App& command, bool& overwrite);

}  // namespace trajcat::cli
