// F-RoPE: scores depend only on time differences, the same physical time gets the same rotation
// at every control rate, inactive tokens stay as they are.
#include "trajcat/nn/rotary.h"

#include <gtest/gtest.h>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"

namespace trajcat::nn {
namespace {

class RotaryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    at::set_num_threads(2);
    at::manual_seed(0);
  }
};

/// q·k after rotating q to time s_q and k to time s_k (x [1, 1, 1, h] each).
double rotated_score(const at::Tensor& q, const at::Tensor& k, double s_q, double s_k) {
  RotaryPositions pq;
  pq.seconds = at::full({1, 1}, s_q, at::kDouble);
  RotaryPositions pk;
  pk.seconds = at::full({1, 1}, s_k, at::kDouble);
  return (apply_frope(q, pq) * apply_frope(k, pk)).sum().item<double>();
}

TEST_F(RotaryTest, ScoreDependsOnlyOnTimeDifference) {
  const int64_t h = 16;
  at::Tensor q = at::randn({1, 1, 1, h}, at::kDouble);
  at::Tensor k = at::randn({1, 1, 1, h}, at::kDouble);
  for (double s_q : {0.0, 0.13, 0.5}) {
    for (double s_k : {0.0, 0.02, 0.77}) {
      const double reference = rotated_score(q, k, s_q, s_k);
      for (double shift : {0.37, -1.25, 12.5, 0.001}) {
        EXPECT_NEAR(rotated_score(q, k, s_q + shift, s_k + shift), reference, 1e-9)
            << "s_q " << s_q << " s_k " << s_k << " shift " << shift;
      }
    }
  }
  // And it does depend on the difference (the rotation is not trivial).
  EXPECT_GT(std::abs(rotated_score(q, k, 0.1, 0.0) - rotated_score(q, k, 0.0, 0.0)), 1e-3);
}

TEST_F(RotaryTest, SamePhysicalTimeSameRotationAtEveryRate) {
  const int64_t h = 8;
  const int64_t n = 10;
  at::Tensor fs = at::tensor({10.0, 25.0});
  at::Tensor fs2 = fs * 2;
  RotaryPositions slow;
  slow.seconds = step_seconds(n, fs);  // [2, n]
  RotaryPositions fast;
  fast.seconds = step_seconds(2 * n, fs2);  // [2, 2n]
  at::Tensor x = at::randn({2, 3, 1, h}).expand({2, 3, 2 * n, h}).contiguous();
  at::Tensor slow_out = apply_frope(x.narrow(2, 0, n), slow);
  at::Tensor fast_out = apply_frope(x, fast);
  // step t at fs and step 2t at 2 fs are the same time t / fs.
  at::Tensor even = fast_out.index(
      {at::indexing::Slice(), at::indexing::Slice(), at::indexing::Slice(0, 2 * n, 2)});
  EXPECT_TRUE(at::allclose(slow_out, even, 1e-6, 1e-6));
  at::Tensor slow_angles = frope_angles(slow, h, at::kFloat);
  at::Tensor fast_angles = frope_angles(fast, h, at::kFloat);
  EXPECT_TRUE(at::allclose(slow_angles, fast_angles.narrow(1, 0, 2 * n).slice(1, 0, 2 * n, 2)));
  // Position units: step 1 at 10 Hz is 0.1 s = 10 units of time_scale 100; pair 0 has ω = 1.
  EXPECT_NEAR(slow_angles[0][1][0].item<double>(), 10.0, 1e-5);
}

TEST_F(RotaryTest, InactiveTokensAreNotRotatedAndNormsArePreserved) {
  const int64_t h = 8;
  at::Tensor x = at::randn({2, 2, 5, h});
  RotaryPositions p;
  p.seconds = at::rand({2, 5}) * 3;
  p.active = at::tensor({0, 0, 1, 1, 1}).to(at::kBool).unsqueeze(0);
  at::Tensor y = apply_frope(x, p);
  EXPECT_TRUE(at::equal(y.narrow(2, 0, 2), x.narrow(2, 0, 2)));
  EXPECT_FALSE(at::allclose(y.narrow(2, 2, 3), x.narrow(2, 2, 3)));
  EXPECT_TRUE(at::allclose(y.norm(2, -1), x.norm(2, -1), 1e-5, 1e-5));
}

TEST_F(RotaryTest, BadArgumentsThrowTrajcatError) {
  RotaryPositions p;
  p.seconds = at::zeros({1, 4});
  EXPECT_THROW(apply_frope(at::zeros({1, 1, 4, 7}), p), Error);  // odd head dim
  EXPECT_THROW(apply_frope(at::zeros({1, 1, 5, 8}), p), Error);  // length mismatch
  p.active = at::ones({1, 4});                                   // not bool
  EXPECT_THROW(apply_frope(at::zeros({1, 1, 4, 8}), p), Error);
  EXPECT_THROW(step_seconds(0, at::ones({2})), Error);
}

}  // namespace
}  // namespace trajcat::nn
