// Per-step timestamps (data/timestamps.h): the helpers, Episode validation, and every reader
// and writer that carries them (CSV time column, robomimic HDF5 timestamps, chunk windows).
// LeRobot's `timestamp` column is tested in lerobot_test.cpp with its fixtures.

#include "trajcat/data/timestamps.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "data/hdf5_handles.h"
#include "support/jittered_log.h"
#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/csv_dataset.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace trajcat::data {
namespace {

using testing::error_of;

using testing::jittered_times;
using testing::ScratchDir;

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

/// CSV text of a jittered log: time, two actions (x = sin, y = time) per row.
std::string jittered_csv(const std::vector<double>& times) {
  std::string text = "time,action_0,action_1\n";
  for (double t : times) text += fmt::format("{:.9f},{:.6f},{:.9f}\n", t, std::sin(3 * t), t);
  return text;
}

TEST(TimestampsTest, StepStatisticsOfAJitteredLog) {
  std::vector<double> times = jittered_times(2000);
  StepStats s = step_stats(times);
  EXPECT_EQ(s.steps, 1999);
  EXPECT_NEAR(s.min, 0.0002, 1e-12);
  EXPECT_NEAR(s.max, 0.004, 1e-12);
  EXPECT_NEAR(s.mean, (times.back() - times.front()) / 1999, 1e-15);
  EXPECT_NEAR(s.median, 0.001, 0.0001);
  EXPECT_FALSE(is_regular(times, 1.0 / s.mean));
  const double fs = nominal_rate(times);
  EXPECT_NEAR(fs, 1.0 / s.mean, 1e-4 * fs);  // the mean rate (snapped only near a whole Hz)
  EXPECT_NEAR(fs, 1000, 50);
  EXPECT_EQ(rate_from_timestamps(times), fs);
  EXPECT_THROW(step_stats({1.0}), Error);
}

TEST(TimestampsTest, RegularTimesAndRates) {
  std::vector<double> times;
  for (int i = 0; i < 40; ++i) {
    times.push_back(2.0 + i / 30.0 + (i % 2 ? 1e-7 : 0.0));  // printed-time noise
  }
  EXPECT_TRUE(is_regular(times, 30));
  EXPECT_FALSE(is_regular(times, 25));
  EXPECT_EQ(rate_from_timestamps(times), 30.0);  // 1 / median, snapped
  EXPECT_TRUE(is_regular({5.0}, 10));
  EXPECT_EQ(nominal_rate({0.0, 0.1, 0.15, 0.3}), 10.0);  // 3 steps over 0.3 s, snapped
}

TEST(TimestampsTest, CheckNamesTheBadStep) {
  EXPECT_NO_THROW(check_timestamps({0.0, 0.001, 0.0015}, 3, "x"));
  EXPECT_CONTAINS(error_of([] {
                    check_timestamps({0.0, 0.001}, 3, "log.csv episode 2");
                  }),
                  "log.csv episode 2: 2 timestamps for 3 frames");
  EXPECT_CONTAINS(error_of([] {
                    check_timestamps({0.0, 0.002, 0.001}, 3, "w");
                  }),
                  "w: timestamp at step 2 is 0.001 s, not after step 1 at 0.002 s");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_CONTAINS(error_of([&] {
                    check_timestamps({0.0, nan}, 2, "w");
                  }),
                  "w: timestamp at step 1 is nan");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_CONTAINS(error_of([&] {
                    check_timestamps({inf, 1.0}, 2, "w");
                  }),
                  "w: timestamp at step 0 is inf");
}

TEST(TimestampsTest, RelativeTimesPadAtTheNominalStep) {
  std::vector<double> times = {10.0, 10.001, 10.003, 10.0035};
  std::vector<double> r = relative_times(times, 1000, 1, 5);
  ASSERT_EQ(r.size(), 5u);
  EXPECT_DOUBLE_EQ(r[0], 0.0);
  EXPECT_NEAR(r[1], 0.002, 1e-12);
  EXPECT_NEAR(r[2], 0.0025, 1e-12);
  EXPECT_NEAR(r[3], 0.0035, 1e-12);  // past the end: + 1 / fs per step
  EXPECT_NEAR(r[4], 0.0045, 1e-12);
  std::vector<double> uniform = relative_times({}, 20, 7, 3);
  EXPECT_EQ(uniform, (std::vector<double>{0.0, 0.05, 0.1}));
  EXPECT_THROW(relative_times(times, 1000, 4, 1), Error);
}

TEST(TimestampsTest, EpisodeValidatesAndTimesItsSteps) {
  Episode e;
  e.fs = 1000;
  e.source = "log.csv";
  e.index = 3;
  e.actions = Array2f(3, 1);
  EXPECT_DOUBLE_EQ(e.time_of(2), 0.002);
  EXPECT_DOUBLE_EQ(e.duration_s(), 0.003);
  e.timestamps = {5.0, 5.0004, 5.0044};
  EXPECT_NO_THROW(e.validate());
  EXPECT_NEAR(e.time_of(2), 0.0044, 1e-12);
  EXPECT_NEAR(e.duration_s(), 0.0054, 1e-12);
  e.timestamps = {5.0, 5.0, 5.1};
  EXPECT_CONTAINS(error_of([&] { e.validate(); }), "log.csv episode 3: timestamp at step 1");
  e.timestamps = {5.0, 5.1};
  EXPECT_CONTAINS(error_of([&] { e.validate(); }), "2 timestamps for 3 frames");
}

TEST(TimestampsTest, JitteredCsvLogLoadsWithItsTimestamps) {
  ScratchDir dir;
  std::vector<double> times = jittered_times(2000);
  std::string path = dir.file("log.csv");
  write_file_atomic(path, jittered_csv(times));
  Dataset ds = read_csv(path, {});
  ASSERT_EQ(ds.episodes.size(), 1u);
  const Episode& e = ds.episodes[0];
  ASSERT_TRUE(e.has_timestamps());
  ASSERT_EQ(e.timestamps.size(), 2000u);
  for (size_t t = 0; t < times.size(); ++t) ASSERT_NEAR(e.timestamps[t], times[t], 1e-9);
  EXPECT_NEAR(e.fs, nominal_rate(e.timestamps), 1e-9);
  EXPECT_NEAR(e.fs, 1000, 50);
  e.validate();
  // --fs within 1% gives the nominal rate; the timestamps stay.
  LoadOptions nominal;
  nominal.fs = std::round(e.fs);
  Dataset given = read_csv(path, nominal);
  EXPECT_EQ(given.episodes[0].fs, std::round(e.fs));
  EXPECT_TRUE(given.episodes[0].has_timestamps());
}

TEST(TimestampsTest, RegularCsvTimeColumnKeepsNoTimestamps) {
  ScratchDir dir;
  std::string text = "time,action_0\n";
  for (int i = 0; i < 40; ++i) text += fmt::format("{:.6f},{}\n", 2.0 + i / 30.0, i);
  std::string path = dir.file("regular.csv");
  write_file_atomic(path, text);
  const Episode e = read_csv(path, {}).episodes[0];
  EXPECT_EQ(e.fs, 30.0);
  EXPECT_FALSE(e.has_timestamps());
}

TEST(TimestampsTest, CsvTimeErrorsNameLineAndColumn) {
  ScratchDir dir;
  std::string path = dir.file("bad.csv");
  write_file_atomic(path, "time,action_0\n0,1\n0.001,2\nnan,3\n");
  EXPECT_CONTAINS(error_of([&] { read_csv(path, {}); }),
                  "'" + path + "' line 4 column 1 ('time'): time nan is not a finite number");
  write_file_atomic(path, "time,action_0\n0,1\n0.002,2\n0.001,3\n");
  EXPECT_CONTAINS(error_of([&] { read_csv(path, {}); }),
                  "line 4 column 1 ('time'): time 0.001 does not increase");
}

TEST(TimestampsTest, RobomimicWriterAndReaderKeepTimestamps) {
  ScratchDir dir;
  Episode e;
  e.timestamps = jittered_times(300, 3, 1.7e9);  // epoch seconds: needs float64
  e.fs = nominal_rate(e.timestamps);
  e.actions = Array2f(300, 2, 0.5f);
  Episode uniform;
  uniform.fs = 50;
  uniform.actions = Array2f(10, 2, 1.0f);
  Dataset ds;
  ds.episodes = {e, uniform};
  std::string path = dir.file("log.hdf5");
  write_robomimic_hdf5(ds, path);
  Dataset back = read_hdf5(path, {});
  ASSERT_EQ(back.episodes.size(), 2u);
  EXPECT_EQ(back.episodes[0].timestamps, e.timestamps);  // bit exact
  EXPECT_EQ(back.episodes[0].fs, e.fs);
  EXPECT_FALSE(back.episodes[1].has_timestamps());
}

/// A robomimic file written by someone else: /data/demo_0 with actions [T, 1] and a
/// `timestamp` dataset of the given shape, and no rate anywhere.
std::string external_file(const ScratchDir& dir, const std::vector<double>& times,
                          std::vector<int64_t> shape, int64_t frames) {
  std::string path = dir.file("external.hdf5");
  hdf5::File file = hdf5::create_file(path);
  hdf5::Group data = hdf5::create_group(file.get(), "data");
  hdf5::Group demo = hdf5::create_group(data.get(), "demo_0");
  std::vector<float> actions(static_cast<size_t>(frames), 1.0f);
  hdf5::write_floats(demo.get(), "actions", {frames, 1}, actions.data());
  hdf5::write_doubles(demo.get(), "timestamp", shape, times.data());
  demo.reset();
  data.reset();
  hdf5::close_file(file, path);
  return path;
}

TEST(TimestampsTest, RobomimicTimestampDatasetGivesTheRate) {
  ScratchDir dir;
  std::vector<double> times = jittered_times(100);
  Episode e = read_hdf5(external_file(dir, times, {100}, 100), {}).episodes[0];
  EXPECT_EQ(e.timestamps, times);
  EXPECT_EQ(e.fs, nominal_rate(times));

  std::vector<double> regular;
  for (int i = 0; i < 100; ++i) regular.push_back(i / 20.0);
  e = read_hdf5(external_file(dir, regular, {100, 1}, 100), {}).episodes[0];
  EXPECT_EQ(e.fs, 20.0);
  EXPECT_FALSE(e.has_timestamps());

  std::string path = external_file(dir, times, {100}, 99);
  EXPECT_CONTAINS(error_of([&] { read_hdf5(path, {}); }),
                  "100 timestamps but 'actions' has 99 rows");
  times[5] = times[4];
  path = external_file(dir, times, {100}, 100);
  EXPECT_CONTAINS(error_of([&] { read_hdf5(path, {}); }),
                  "/data/demo_0/timestamp: timestamp at step 5");
}

TEST(TimestampsTest, WindowsOfATimestampedEpisodeCarryTheirTimes) {
  Episode e;
  e.timestamps = {0.0, 0.001, 0.003, 0.0032, 0.0042};
  e.fs = 1000;
  e.actions = Array2f(5, 1, 1.0f);
  Chunk c = extract_chunk(e, 2, 4);
  ASSERT_EQ(c.times.size(), 4u);
  EXPECT_NEAR(c.times[1], 0.0002, 1e-12);
  EXPECT_NEAR(c.times[2], 0.0012, 1e-12);
  EXPECT_NEAR(c.times[3], 0.0022, 1e-12);  // padding: one nominal step later
  Episode plain;
  plain.fs = 1000;
  plain.actions = Array2f(5, 1, 2.0f);
  Chunk u = extract_chunk(plain, 0, 4);
  EXPECT_TRUE(u.times.empty());
  ChunkBatch b = make_batch({c, u});
  ASSERT_EQ(b.times.size(), 8u);
  EXPECT_FLOAT_EQ(b.times[2], 0.0012f);
  EXPECT_FLOAT_EQ(b.times[7], 0.003f);  // the uniform chunk: t / fs
  EXPECT_TRUE(make_batch({u, u}).times.empty());

  Dataset ds;
  ds.episodes = {e};
  ChunkSpec spec;
  spec.chunk_size = 3;
  ChunkSampler sampler(ds, spec, 1);
  EXPECT_EQ(sampler.chunk_at(1).times.size(), 3u);
  EXPECT_EQ(sampler.sample_batch(2).times.size(), 6u);
}

}  // namespace
}  // namespace trajcat::data
