// The tokenizer trainer's chunk augmentations: what each keeps, the range of its draws, and that
// a data-parallel shard gets exactly its rows of the global batch's draws.
#include "trajcat/codec/chunk_augment.h"

#include <gtest/gtest.h>

#include <cmath>

#include <ATen/ATen.h>

namespace trajcat::codec {
namespace {

/// B chunks of N steps, D dims of distinct slow curves; the last chunk has 3 padded steps
/// holding junk that must not move its mean.
ChunkTensors chunks(int64_t B = 6, int64_t N = 10, int64_t D = 3) {
  ChunkTensors c;
  const at::Tensor t = at::arange(N, at::kFloat).view({1, N, 1});
  const at::Tensor b = at::arange(B, at::kFloat).view({B, 1, 1});
  const at::Tensor d = at::arange(D, at::kFloat).view({1, 1, D});
  c.actions = at::sin(0.3 * t * (d + 1) + b) + 0.1 * d;
  c.mask = at::ones({B, N}, at::kBool);
  c.mask[B - 1].narrow(0, N - 3, 3).fill_(false);
  c.actions[B - 1].narrow(0, N - 3, 3).fill_(100.0);
  c.fs = at::full({B}, 20.0f);
  return c;
}

at::Tensor real_mean(const ChunkTensors& c) {
  const at::Tensor real = c.mask.unsqueeze(2).to(at::kFloat);
  return (c.actions * real).sum(1, true) / real.sum(1, true);
}

TEST(ChunkAugmentTest, ShiftAddsOneBoundedOffsetPerChunkAndDimension) {
  const ChunkTensors original = chunks();
  ChunkTensors shifted = chunks();
  augment_shift(shifted, 0.5, {7, 3});
  const at::Tensor offset = shifted.actions - original.actions;  // [B, N, D]
  EXPECT_TRUE(offset.allclose(offset.narrow(1, 0, 1).expand_as(offset), 1e-5, 2e-5));
  EXPECT_LE(offset.abs().max().item<float>(), 0.5f);
  EXPECT_GT(offset.std().item<float>(), 0.05f);  // not all equal
  ChunkTensors again = chunks();
  augment_shift(again, 0.5, {7, 3});
  EXPECT_TRUE(again.actions.equal(shifted.actions));  // (seed, step) fixes the draw
  ChunkTensors other_step = chunks();
  augment_shift(other_step, 0.5, {7, 4});
  EXPECT_FALSE(other_step.actions.equal(shifted.actions));
}

TEST(ChunkAugmentTest, ScaleKeepsEachChunksMeanAndScalesItsMotionWithinTheRange) {
  const double range = 0.7;
  const ChunkTensors original = chunks();
  ChunkTensors scaled = chunks();
  augment_scale(scaled, range, {7, 3});
  // The mean over real steps is kept, padded junk included in neither mean.
  EXPECT_TRUE(real_mean(scaled).allclose(real_mean(original), 1e-5, 1e-5));
  // One gain per chunk and dimension over the real steps, inside [e^−range, e^range].
  const int64_t real_steps = 7;  // the shortest chunk's
  const at::Tensor before = (original.actions - real_mean(original)).narrow(1, 0, real_steps);
  const at::Tensor after = (scaled.actions - real_mean(scaled)).narrow(1, 0, real_steps);
  const at::Tensor gain = (after * before).sum(1) / (before * before).sum(1);  // [B, D]
  EXPECT_TRUE(after.allclose(before * gain.unsqueeze(1), 1e-4, 1e-5));
  EXPECT_GE(gain.min().item<float>(), std::exp(-range) - 1e-4);
  EXPECT_LE(gain.max().item<float>(), std::exp(range) + 1e-4);
  EXPECT_GT(gain.max().item<float>() / gain.min().item<float>(), 1.3f);  // they differ
}

TEST(ChunkAugmentTest, RotateTurnsSomeChunksMotionAndKeepsItsMeanAndEnergy) {
  const ChunkTensors original = chunks(40);
  ChunkTensors turned = chunks(40);
  augment_rotate(turned, 0.5, {7, 3});
  EXPECT_TRUE(real_mean(turned).allclose(real_mean(original), 1e-5, 1e-5));
  const int64_t real_steps = 7;  // the shortest chunk's
  const at::Tensor before = (original.actions - real_mean(original)).narrow(1, 0, real_steps);
  const at::Tensor after = (turned.actions - real_mean(turned)).narrow(1, 0, real_steps);
  int rotated = 0;
  for (int64_t b = 0; b < 40; ++b) {
    // after_b = before_b Qᵀ: recover Q by least squares and check it is orthogonal, and that
    // the motion's energy at every step is kept (a rotation, not a gain).
    const at::Tensor x = before[b], y = after[b];
    const at::Tensor q = std::get<0>(at::linalg_lstsq(x, y)).transpose(0, 1);
    EXPECT_TRUE(at::mm(q, q.transpose(0, 1)).allclose(at::eye(3), 1e-3, 1e-3)) << b;
    EXPECT_TRUE(y.norm(2, 1).allclose(x.norm(2, 1), 1e-4, 1e-4)) << b;
    if (!y.allclose(x, 1e-5, 1e-5)) ++rotated;
  }
  EXPECT_GT(rotated, 8);  // about half the chunks
  EXPECT_LT(rotated, 32);
  ChunkTensors none = chunks(40);
  augment_rotate(none, 0.0, {7, 3});
  EXPECT_TRUE(none.actions.allclose(original.actions, 1e-6, 1e-6));
}

TEST(ChunkAugmentTest, AShardGetsItsRowsOfTheGlobalDraw) {
  ChunkTensors whole = chunks(6);
  augment_scale(whole, 0.5, {11, 2});
  augment_rotate(whole, 0.5, {11, 2});
  augment_shift(whole, 0.5, {11, 2});
  ChunkTensors shard = chunks(6);
  shard.actions = shard.actions.narrow(0, 2, 3).clone();
  shard.mask = shard.mask.narrow(0, 2, 3).clone();
  augment_scale(shard, 0.5, {11, 2, 6, 2});
  augment_rotate(shard, 0.5, {11, 2, 6, 2});
  augment_shift(shard, 0.5, {11, 2, 6, 2});
  EXPECT_TRUE(shard.actions.allclose(whole.actions.narrow(0, 2, 3), 1e-6, 1e-6));
}

}  // namespace
}  // namespace trajcat::codec
