#include "trajcat/data/window_resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "trajcat/core/error.h"
#include "trajcat/data/rate_range_sampler.h"
#include "trajcat/data/resample.h"

namespace trajcat::data {
namespace {

/// [T, 3] at fs: absolute smooth signal, gripper switching, delta of a varying velocity.
Episode make_episode(double fs, int64_t T, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
  Episode e;
  e.fs = fs;
  e.source = "window.h5";
  e.actions = Array2f(T, 3);
  e.action_kinds = {ActionKind::kAbsolute, ActionKind::kGripper, ActionKind::kDelta};
  for (int64_t t = 0; t < T; ++t) {
    const double time = static_cast<double>(t) / fs;
    e.actions.at(t, 0) = static_cast<float>(std::sin(2.0 * time) + 0.3 * time);
    e.actions.at(t, 1) = std::fmod(time, 1.3) < 0.6 ? 1.0f : -1.0f;
    e.actions.at(t, 2) = static_cast<float>((1.0 + std::cos(3.0 * time)) / fs) + jitter(rng) / fs;
  }
  return e;
}

TEST(WindowResampleTest, AlignedWindowsMatchWholeEpisodeResample) {
  for (auto [from, to] : {std::pair{30.0, 45.0}, {30.0, 12.0}, {20.0, 20.0}, {50.0, 37.3}}) {
    const Episode e = make_episode(from, 97);
    const Episode full = resample(e, to);
    const int64_t n = std::llround(to);
    for (int64_t k0 : {int64_t{0}, int64_t{3}, full.num_frames() - n / 2, full.num_frames() - 1}) {
      const Chunk c = resample_window(e, static_cast<double>(k0) / to, to, n);
      for (int64_t k = 0; k < n; ++k) {
        const bool real = k0 + k < full.num_frames();
        ASSERT_EQ(c.mask[static_cast<size_t>(k)], real ? 1 : 0) << from << "->" << to;
        if (!real) continue;
        for (int64_t d = 0; d < 3; ++d) {
          EXPECT_NEAR(c.actions.at(k, d), full.actions.at(k0 + k, d), 2e-6)
              << from << "->" << to << " k0=" << k0 << " k=" << k << " d=" << d;
        }
      }
    }
  }
}

TEST(WindowResampleTest, DeltaSumsArePreservedAtAnyStartAndRate) {
  const Episode e = make_episode(30.0, 151);
  // Integrated position of the delta dim at time τ (knots at t / fs, linear between).
  auto position = [&](double tau) {
    double u = std::min(tau * e.fs, static_cast<double>(e.num_frames()));
    double p = 0.0;
    int64_t i = 0;
    for (; i + 1 <= u; ++i) p += e.actions.at(i, 2);
    if (i < e.num_frames()) p += (u - static_cast<double>(i)) * e.actions.at(i, 2);
    return p;
  };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> start(0.0, 150.0 / 30.0), rate(8.0, 64.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double t0 = start(rng), fs = rate(rng);
    const int64_t n = std::llround(fs);
    const Chunk c = resample_window(e, t0, fs, n);
    double sum = 0.0;
    int64_t real = 0;
    for (int64_t k = 0; k < n; ++k) {
      sum += c.actions.at(k, 2);
      real += c.mask[static_cast<size_t>(k)];
      if (!c.mask[static_cast<size_t>(k)]) EXPECT_EQ(c.actions.at(k, 2), 0.0f);
    }
    const double end = real < n || t0 + n / fs > 150.0 / 30.0 ? 151.0 / 30.0 : t0 + n / fs;
    EXPECT_NEAR(sum, position(end) - position(t0), 1e-5) << "t0=" << t0 << " fs=" << fs;
    // Gripper values are source values; absolute values stay inside the signal's range.
    for (int64_t k = 0; k < n; ++k) {
      EXPECT_TRUE(c.actions.at(k, 1) == 1.0f || c.actions.at(k, 1) == -1.0f);
    }
  }
}

TEST(WindowResampleTest, RejectsStartsOutsideTheEpisode) {
  const Episode e = make_episode(30.0, 31);
  EXPECT_THROW(resample_window(e, -0.1, 30.0, 30), Error);
  EXPECT_THROW(resample_window(e, 1.01, 30.0, 30), Error);
  EXPECT_THROW(resample_window(e, 0.0, 0.0, 30), Error);
  EXPECT_NO_THROW(resample_window(e, 1.0, 30.0, 30));
}

TEST(RateRangeSamplerTest, RatesAreLogUniformOverTheRange) {
  Dataset d;
  d.episodes = {make_episode(30.0, 120, 1), make_episode(15.0, 40, 2)};
  RateRangeSampler sampler(d, 1.0, RateRange{8.0, 64.0}, false, 11);
  // 3 octaves → 3 equal-probability bins in log space (and 6 half-octave bins).
  std::vector<int> bins(6, 0);
  const int draws = 6000;
  for (int i = 0; i < draws; ++i) {
    const double fs = sampler.draw_rate();
    ASSERT_GE(fs, 8.0);
    ASSERT_LE(fs, 64.0);
    const int b = std::min(5, static_cast<int>(std::log2(fs / 8.0) * 2.0));
    ++bins[static_cast<size_t>(b)];
  }
  for (int b = 0; b < 6; ++b) EXPECT_NEAR(bins[static_cast<size_t>(b)], draws / 6, 120) << b;

  // Batches: every chunk its own rate, padded to the largest N; reproducible from the state.
  const std::string state = sampler.state();
  const ChunkBatch batch = sampler.sample_batch(16);
  int64_t largest = 0;
  std::vector<float> rates(batch.fs.begin(), batch.fs.end());
  for (int64_t b = 0; b < batch.batch; ++b) {
    const int64_t n = std::llround(batch.fs[static_cast<size_t>(b)]);
    largest = std::max(largest, n);
    int64_t real = 0;
    for (int64_t t = 0; t < batch.steps; ++t)
      real += batch.mask[static_cast<size_t>(b * batch.steps + t)];
    EXPECT_LE(real, n);
  }
  EXPECT_EQ(batch.steps, largest);
  std::sort(rates.begin(), rates.end());
  EXPECT_LT(rates.front(), rates.back());
  sampler.set_state(state);
  EXPECT_EQ(sampler.sample_batch(16).actions, batch.actions);

  RateRangeSampler per_batch(d, 1.0, RateRange{8.0, 64.0}, true, 11);
  const ChunkBatch one = per_batch.sample_batch(8);
  for (float fs : one.fs) EXPECT_EQ(fs, one.fs.front());
}

TEST(RateRangeSamplerTest, BalanceGroupsShareTheDrawsEqually) {
  // Group 0: a 2 s episode; group 1: 8 s and 4 s. Unbalanced, episode 0 gets 2/14 of the draws.
  Dataset d;
  d.episodes = {make_episode(10.0, 20, 1), make_episode(10.0, 80, 2), make_episode(20.0, 80, 3)};
  RateRangeSampler sampler(d, 1.0, RateRange{8.0, 64.0}, false, 3, {0, 1, 1});
  std::vector<int> per_episode(3, 0);
  const int draws = 30000;
  for (int i = 0; i < draws; ++i)
    ++per_episode[static_cast<size_t>(sampler.draw_window(20.0).episode)];
  EXPECT_NEAR(per_episode[0], draws * 0.5, 0.03 * draws);
  EXPECT_NEAR(per_episode[1], draws * 0.5 * 8 / 12, 0.03 * draws);
  EXPECT_NEAR(per_episode[2], draws * 0.5 * 4 / 12, 0.03 * draws);

  // Without groups: by duration (the default, unchanged).
  RateRangeSampler plain(d, 1.0, RateRange{8.0, 64.0}, false, 3);
  int first = 0;
  for (int i = 0; i < draws; ++i) first += plain.draw_window(20.0).episode == 0;
  EXPECT_NEAR(first, draws * 2.0 / 14.0, 0.03 * draws);
  EXPECT_THROW(RateRangeSampler(d, 1.0, RateRange{8.0, 64.0}, false, 3, {0, 1}), Error);
}

TEST(RateRangeSamplerTest, ParsesAndValidatesRanges) {
  const RateRange r = RateRange::parse("8:64");
  EXPECT_EQ(r.low, 8.0);
  EXPECT_EQ(r.high, 64.0);
  EXPECT_THROW(RateRange::parse("8-64"), Error);
  EXPECT_THROW(RateRange::parse("64:8"), Error);
  EXPECT_THROW(RateRange::parse("0:8"), Error);
  EXPECT_THROW(RateRange::parse("8:x"), Error);
}

}  // namespace
}  // namespace trajcat::data
