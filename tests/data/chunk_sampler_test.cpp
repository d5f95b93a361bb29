#include "trajcat/data/chunk_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

/// Episode with dims [absolute, delta, gripper]; action value at step t, dim d = 100 d + t + 1.
Episode make_episode(double fs, int64_t T, int64_t index = 0) {
  Episode e;
  e.fs = fs;
  e.index = index;
  e.source = "chunks.h5";
  e.actions = Array2f(T, 3);
  e.action_kinds = {ActionKind::kAbsolute, ActionKind::kDelta, ActionKind::kGripper};
  for (int64_t t = 0; t < T; ++t) {
    for (int64_t d = 0; d < 3; ++d) e.actions.at(t, d) = static_cast<float>(100 * d + t + 1);
  }
  return e;
}

Dataset make_dataset(std::vector<std::pair<double, int64_t>> rate_frames) {
  Dataset d;
  d.source = "chunks.h5";
  for (size_t i = 0; i < rate_frames.size(); ++i) {
    d.episodes.push_back(
        make_episode(rate_frames[i].first, rate_frames[i].second, static_cast<int64_t>(i)));
  }
  return d;
}

TEST(ChunkSamplerTest, ChunkSizeFromWindow) {
  ChunkSpec spec;
  EXPECT_EQ(spec.steps_at(10), 10);
  EXPECT_EQ(spec.steps_at(30), 30);
  EXPECT_EQ(spec.steps_at(50), 50);
  EXPECT_EQ(spec.steps_at(16.7), 17);
  spec.window_s = 0.5;
  EXPECT_EQ(spec.steps_at(10), 5);
  EXPECT_EQ(spec.steps_at(30), 15);
  EXPECT_EQ(spec.steps_at(45), 23);  // round(22.5) = 23, half away from zero
  spec.chunk_size = 8;
  EXPECT_EQ(spec.steps_at(10), 8);
  EXPECT_EQ(spec.steps_at(50), 8);
}

TEST(ChunkSamplerTest, BadSpecsAreErrors) {
  ChunkSpec spec;
  spec.chunk_size = 0;
  EXPECT_THROW(spec.steps_at(10), Error);
  spec.chunk_size.reset();
  spec.window_s = 0.0;
  EXPECT_THROW(spec.steps_at(10), Error);
  spec.window_s = std::nan("");
  EXPECT_THROW(spec.steps_at(10), Error);
  spec.window_s = 0.04;  // 0.4 steps at 10 Hz, 2 at 50 Hz
  EXPECT_EQ(spec.steps_at(50), 2);
  EXPECT_THROW(spec.steps_at(10), Error);
  try {
    ChunkSampler sampler(make_dataset({{50, 20}, {10, 20}}), spec);
    ADD_FAILURE() << "no error for a window shorter than one step at 10 Hz";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("chunks.h5 episode 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("10 Hz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ChunkSampler(Dataset{}), Error);
  ChunkSpec zero;
  zero.chunk_size = 0;
  EXPECT_THROW(ChunkSampler(make_dataset({{10, 5}}), zero), Error);
}

TEST(ChunkSamplerTest, PaddingAtEpisodeEnd) {
  Episode e = make_episode(10, 12);
  for (int64_t start = 0; start < 12; ++start) {
    Chunk c = extract_chunk(e, start, 5);
    ASSERT_EQ(c.steps(), 5);
    ASSERT_EQ(c.actions.cols, 3);
    const int64_t real = std::min<int64_t>(5, 12 - start);
    EXPECT_EQ(c.num_valid(), real) << "start=" << start;
    for (int64_t t = 0; t < 5; ++t) {
      EXPECT_EQ(c.mask[t], t < real ? 1 : 0);
      if (t < real) {
        for (int64_t d = 0; d < 3; ++d) EXPECT_EQ(c.actions.at(t, d), e.actions.at(start + t, d));
      } else {
        EXPECT_EQ(c.actions.at(t, 0), e.actions.at(11, 0)) << "absolute repeats last";
        EXPECT_EQ(c.actions.at(t, 1), 0.0f) << "delta pads with zeros";
        EXPECT_EQ(c.actions.at(t, 2), e.actions.at(11, 2)) << "gripper repeats last";
      }
    }
    EXPECT_EQ(c.start, start);
    EXPECT_EQ(c.fs, 10.0);
  }
  EXPECT_THROW(extract_chunk(e, 12, 5), Error);
  EXPECT_THROW(extract_chunk(e, -1, 5), Error);
  EXPECT_THROW(extract_chunk(e, 0, 0), Error);
}

TEST(ChunkSamplerTest, WindowsCoverEveryStepOfMixedRateDataset) {
  Dataset d = make_dataset({{10, 25}, {30, 40}, {50, 7}, {30, 3}});
  ChunkSampler sampler(d);
  ASSERT_EQ(sampler.size(), 25 + 40 + 7 + 3);
  std::map<int64_t, int64_t> padded_per_episode;
  int64_t i = 0;
  for (int64_t e = 0; e < 4; ++e) {
    const Episode& ep = d.episodes[static_cast<size_t>(e)];
    const int64_t N = std::llround(ep.fs);
    EXPECT_EQ(sampler.steps_of_episode(e), N);
    for (int64_t s = 0; s < ep.num_frames(); ++s, ++i) {
      EXPECT_EQ(sampler.window(i), std::make_pair(e, s));
      Chunk c = sampler.chunk_at(i);
      EXPECT_EQ(c.episode, e);
      EXPECT_EQ(c.start, s);
      EXPECT_EQ(c.fs, ep.fs);
      EXPECT_EQ(c.steps(), N);
      EXPECT_EQ(c.num_valid(), std::min(N, ep.num_frames() - s));
      EXPECT_EQ(c.actions.at(0, 0), ep.actions.at(s, 0)) << "never mixes episodes";
      padded_per_episode[e] += N - c.num_valid();
    }
  }
  // Episode of T frames with N-step windows: padding total = Σ_s max(0, N - (T - s)).
  EXPECT_EQ(padded_per_episode[0], 0 + 9 * 10 / 2 + 0);  // T=25, N=10: 1+..+9
  EXPECT_EQ(padded_per_episode[1], 29 * 30 / 2);         // T=40, N=30: 1+..+29
  EXPECT_EQ(padded_per_episode[2], 7 * 50 - 7 * 8 / 2);  // T=7 < N=50
  EXPECT_EQ(padded_per_episode[3], 3 * 30 - 3 * 4 / 2);  // T=3 < N=30
  EXPECT_THROW(sampler.chunk_at(sampler.size()), Error);
  EXPECT_THROW(sampler.chunk_at(-1), Error);
}

TEST(ChunkSamplerTest, BatchesShareChunkSizeAndCoverAllRates) {
  ChunkSampler sampler(make_dataset({{10, 30}, {30, 30}, {50, 30}}), ChunkSpec{}, 42);
  std::set<int64_t> sizes_seen;
  for (int round = 0; round < 300; ++round) {
    std::vector<Chunk> batch = sampler.sample(4);
    ASSERT_EQ(batch.size(), 4u);
    for (const Chunk& c : batch) {
      EXPECT_EQ(c.steps(), batch[0].steps());
      EXPECT_EQ(c.fs, batch[0].fs);  // here each rate has its own N
    }
    sizes_seen.insert(batch[0].steps());
  }
  EXPECT_EQ(sizes_seen, (std::set<int64_t>{10, 30, 50}));
}

TEST(ChunkSamplerTest, SamplesAreUniformOverWindows) {
  ChunkSampler sampler(make_dataset({{10, 5}, {20, 15}}), ChunkSpec{}, 3);
  std::vector<int> hits(static_cast<size_t>(sampler.size()), 0);
  const int draws = 40000;
  for (int i = 0; i < draws / 8; ++i) {
    for (int64_t idx : sampler.sample_indices(8)) ++hits[static_cast<size_t>(idx)];
  }
  const double expected = static_cast<double>(draws) / sampler.size();
  for (int h : hits) EXPECT_NEAR(h, expected, 0.15 * expected);
}

TEST(ChunkSamplerTest, BalanceGroupsShareTheWindowsEqually) {
  // Group 0: one short episode (10 frames, 10 Hz); group 1: 90 + 60 frames at 10 and 20 Hz.
  Dataset d = make_dataset({{10, 10}, {10, 90}, {20, 60}});
  ChunkSampler sampler(d, ChunkSpec{}, 5, {0, 1, 1});
  std::vector<int> per_episode(3, 0);
  std::vector<int> hits(static_cast<size_t>(sampler.size()), 0);
  const int draws = 60000;
  for (int i = 0; i < draws / 6; ++i) {
    const std::vector<int64_t> batch = sampler.sample_indices(6);
    const int64_t e = sampler.window(batch.front()).first;
    for (int64_t idx : batch) {
      // One N per batch: the 10 Hz episodes share N = 10, the 20 Hz one N = 20.
      EXPECT_EQ(sampler.steps_of_episode(sampler.window(idx).first), sampler.steps_of_episode(e));
      ++per_episode[static_cast<size_t>(sampler.window(idx).first)];
      ++hits[static_cast<size_t>(idx)];
    }
  }
  // Half the windows from the 10-frame episode; the other half by frames within group 1.
  EXPECT_NEAR(per_episode[0], draws * 0.5, 0.03 * draws);
  EXPECT_NEAR(per_episode[1], draws * 0.5 * 90 / 150, 0.03 * draws);
  EXPECT_NEAR(per_episode[2], draws * 0.5 * 60 / 150, 0.03 * draws);
  // Every window of a group alike: episode 0's ten windows each about a tenth of its share.
  for (int64_t i = 0; i < 10; ++i) EXPECT_NEAR(hits[static_cast<size_t>(i)], draws * 0.05, 450);

  // Reproducible from the seed, and different from the unbalanced draws.
  ChunkSampler again(d, ChunkSpec{}, 5, {0, 1, 1});
  ChunkSampler plain(d, ChunkSpec{}, 5);
  const std::vector<int64_t> first = again.sample_indices(32);
  EXPECT_EQ(first, ChunkSampler(d, ChunkSpec{}, 5, {0, 1, 1}).sample_indices(32));
  EXPECT_NE(first, plain.sample_indices(32));
}

TEST(ChunkSamplerTest, BadBalanceGroupsAreErrors) {
  Dataset d = make_dataset({{10, 10}, {10, 20}});
  EXPECT_THROW(ChunkSampler(d, ChunkSpec{}, 0, {0}), Error);      // one id per episode
  EXPECT_THROW(ChunkSampler(d, ChunkSpec{}, 0, {0, -1}), Error);  // ids are >= 0
  // Unused ids in between are fine: only the groups present share the windows.
  EXPECT_NO_THROW(ChunkSampler(d, ChunkSpec{}, 0, {0, 3}));
}

TEST(ChunkSamplerTest, DeterministicAndStateRestores) {
  Dataset d = make_dataset({{10, 30}, {30, 50}, {50, 20}});
  ChunkSampler a(d, ChunkSpec{}, 7);
  ChunkSampler b(d, ChunkSpec{}, 7);
  ChunkSampler c(d, ChunkSpec{}, 8);
  bool differs = false;
  for (int i = 0; i < 20; ++i) {
    auto ia = a.sample_indices(16);
    EXPECT_EQ(ia, b.sample_indices(16));
    differs = differs || ia != c.sample_indices(16);
  }
  EXPECT_TRUE(differs) << "different seeds gave identical streams";

  const std::string saved = a.state();
  std::vector<std::vector<int64_t>> expected;
  for (int i = 0; i < 5; ++i) expected.push_back(a.sample_indices(16));
  ChunkSampler resumed(d, ChunkSpec{}, 999);
  resumed.set_state(saved);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(resumed.sample_indices(16), expected[i]);
  EXPECT_EQ(resumed.state(), a.state());

  EXPECT_THROW(resumed.set_state("not a state"), Error);
  EXPECT_THROW(resumed.set_state(saved + " trailing"), Error);
  EXPECT_THROW(resumed.set_state(""), Error);
  EXPECT_EQ(resumed.state(), a.state()) << "a failed restore must leave the state alone";
  EXPECT_THROW(a.sample_indices(0), Error);
}

TEST(ChunkSamplerTest, MakeBatchLayout) {
  ChunkSpec spec;
  spec.chunk_size = 6;
  ChunkSampler sampler(make_dataset({{10, 8}, {30, 4}}), spec);
  std::vector<Chunk> chunks = {sampler.chunk_at(0), sampler.chunk_at(5), sampler.chunk_at(9)};
  ChunkBatch b = make_batch(chunks);
  EXPECT_EQ(b.batch, 3);
  EXPECT_EQ(b.steps, 6);
  EXPECT_EQ(b.dim, 3);
  ASSERT_EQ(b.actions.size(), 3u * 6 * 3);
  ASSERT_EQ(b.mask.size(), 3u * 6);
  EXPECT_EQ(b.fs, (std::vector<float>{10, 10, 30}));
  EXPECT_EQ(b.episode, (std::vector<int64_t>{0, 0, 1}));
  EXPECT_EQ(b.start, (std::vector<int64_t>{0, 5, 1}));
  for (int64_t i = 0; i < 3; ++i) {
    for (int64_t t = 0; t < 6; ++t) {
      EXPECT_EQ(b.mask[i * 6 + t], chunks[i].mask[t]);
      for (int64_t d = 0; d < 3; ++d) {
        EXPECT_EQ(b.actions[(i * 6 + t) * 3 + d], chunks[i].actions.at(t, d));
      }
    }
  }
  EXPECT_EQ(std::count(b.mask.begin(), b.mask.end(), 1), 6 + 3 + 3);
  // Fixed chunk size: one group, so batches mix rates freely.
  ChunkBatch sampled = sampler.sample_batch(32);
  EXPECT_EQ(sampled.batch, 32);
  EXPECT_EQ(sampled.steps, 6);

  chunks.push_back(extract_chunk(make_episode(10, 8), 0, 4));
  EXPECT_THROW(make_batch(chunks), Error);
  EXPECT_THROW(make_batch({}), Error);
}

}  // namespace
}  // namespace trajcat::data
