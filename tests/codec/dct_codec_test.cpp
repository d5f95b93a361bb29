// The DCT-continuous codec: exact inversion with all coefficients, exact on cosines it keeps,
// rate-independent codes and evaluation of the series at other lengths.

#include "trajcat/codec/dct_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "codec/synthetic_actions.h"
#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// A codec fitted on smooth data of amplitude ~3, so test signals in [−1, 1] are never clipped.
DctCodec fitted(int64_t coefficients) {
  data::ChunkSampler sampler(testdata::smooth_dataset({20.0}, 4, 2, 10.0, 5, 3.0), {}, 0);
  DctCodec codec(nlohmann::json{{"coefficients", coefficients}});
  codec.fit(sampler, {});
  return codec;
}

TEST(DctCodecTest, AllCoefficientsInvertExactly) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int64_t m : {20, 32}) {
    DctCodec codec = fitted(m);
    data::Array2f chunk(20, 2);
    for (float& v : chunk.values) v = u(rng);
    const Code code = codec.encode(chunk, 20.0);
    ASSERT_EQ(code.shape, (std::vector<int64_t>{m, 2}));
    EXPECT_LT(testdata::max_abs_diff(codec.decode(code, 20.0, 20), chunk), 1e-5) << m;
  }
}

TEST(DctCodecTest, ConstantAndKeptCosinesAreExact) {
  DctCodec one = fitted(1);
  data::Array2f constant(17, 2);
  for (int64_t s = 0; s < 17; ++s) {
    constant.at(s, 0) = 0.4f;
    constant.at(s, 1) = -0.7f;
  }
  EXPECT_LT(testdata::max_abs_diff(one.decode(one.encode(constant, 17.0), 17.0, 17), constant),
            1e-5);
  const data::Array2f longer = one.decode(one.encode(constant, 17.0), 40.0, 40);
  for (int64_t t = 0; t < 40; ++t) {
    EXPECT_NEAR(longer.at(t, 0), 0.4, 1e-5);
    EXPECT_NEAR(longer.at(t, 1), -0.7, 1e-5);
  }

  // cos(π k (s + ½) / N) with k = 3 is kept by M = 4 and lost by M = 3.
  const int64_t n = 24;
  data::Array2f wave(n, 2);
  for (int64_t s = 0; s < n; ++s) {
    wave.at(s, 0) = static_cast<float>(0.8 * std::cos(kPi * 3.0 * (s + 0.5) / n));
    wave.at(s, 1) = static_cast<float>(0.1 + 0.5 * std::cos(kPi * 1.0 * (s + 0.5) / n));
  }
  DctCodec four = fitted(4), three = fitted(3);
  EXPECT_LT(testdata::max_abs_diff(four.decode(four.encode(wave, 24.0), 24.0, n), wave), 1e-5);
  EXPECT_GT(testdata::max_abs_diff(three.decode(three.encode(wave, 24.0), 24.0, n), wave), 0.5);
  // Decoded at another n, the kept series is the same curve on the new grid.
  const data::Array2f fine = four.decode(four.encode(wave, 24.0), 60.0, 60);
  for (int64_t t = 0; t < 60; ++t) {
    EXPECT_NEAR(fine.at(t, 0), 0.8 * std::cos(kPi * 3.0 * (t + 0.5) / 60.0), 1e-5) << t;
    EXPECT_NEAR(fine.at(t, 1), 0.1 + 0.5 * std::cos(kPi * (t + 0.5) / 60.0), 1e-5) << t;
  }
}

TEST(DctCodecTest, CodeDoesNotDependOnTheRate) {
  DctCodec codec = fitted(6);
  testdata::SmoothMotion motion(2, 3, 0.7);
  // One second of the same motion at 25 and 50 Hz (sampled at the cell centres).
  auto sample = [&](int64_t n) {
    data::Array2f out(n, 2);
    for (int64_t s = 0; s < n; ++s) {
      for (int64_t d = 0; d < 2; ++d)
        out.at(s, d) = static_cast<float>(motion.at((s + 0.5) / n, d));
    }
    return out;
  };
  const Code a = codec.encode(sample(25), 25.0), b = codec.encode(sample(50), 50.0);
  ASSERT_EQ(a.values.size(), b.values.size());
  for (size_t i = 0; i < a.values.size(); ++i) EXPECT_NEAR(a.values[i], b.values[i], 0.01) << i;
  EXPECT_DOUBLE_EQ(codec.code_size(25.0, 25), 12.0);
  EXPECT_DOUBLE_EQ(codec.code_size(50.0, 50), 12.0);
}

TEST(DctCodecTest, ShortChunksAndOptions) {
  DctCodec codec = fitted(8);
  data::Array2f tiny(3, 2, 0.25f);
  const Code code = codec.encode(tiny, 3.0);
  ASSERT_EQ(code.shape, (std::vector<int64_t>{8, 2}));
  EXPECT_LT(testdata::max_abs_diff(codec.decode(code, 3.0, 3), tiny), 1e-5);
  Code wrong = code;
  wrong.shape = {4, 2};
  wrong.values.resize(8);
  EXPECT_THROW(codec.decode(wrong, 3.0, 3), Error);
  EXPECT_THROW(DctCodec(nlohmann::json{{"coefficients", 0}}), Error);
  EXPECT_THROW(DctCodec(nlohmann::json{{"coefficients", "eight"}}), Error);
  EXPECT_THROW(DctCodec(nlohmann::json{{"coeffs", 8}}), Error);
  // The options' field list names the valid keys and the field that is wrong.
  const std::string unknown = ::trajcat::testing::error_of([] {
    DctCodec(nlohmann::json{{"coeffs", 8}});
  });
  EXPECT_NE(unknown.find("dct codec options: unknown field 'coeffs'"), std::string::npos)
      << unknown;
  EXPECT_NE(unknown.find("coefficients"), std::string::npos) << unknown;
  const std::string fractional = ::trajcat::testing::error_of([] {
    DctCodec(nlohmann::json{{"coefficients", 2.5}});
  });
  EXPECT_NE(fractional.find("'coefficients' must be an integer"), std::string::npos) << fractional;
  const std::string range = ::trajcat::testing::error_of([] {
    DctCodec(nlohmann::json{{"coefficients", 0}});
  });
  EXPECT_NE(range.find("option 'coefficients' must be in [1, 4096], got 0"), std::string::npos)
      << range;
  EXPECT_EQ(DctCodec(nlohmann::json{{"coefficients", 4}}).options(),
            (nlohmann::json{{"coefficients", 4}}));
  EXPECT_EQ(DctCodec(nlohmann::json()).coefficients(), 8);
  EXPECT_EQ(codec.label(), "dct M=8");
}

}  // namespace
}  // namespace trajcat::codec
