#include "trajcat/data/normalizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using Json = nlohmann::json;

/// [T, 3]: dim 0 = 0..T-1, dim 1 = random normal(2, 3), dim 2 = constant 5.
Array2f make_array(int64_t T, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(2.0f, 3.0f);
  Array2f a(T, 3);
  for (int64_t t = 0; t < T; ++t) {
    a.at(t, 0) = static_cast<float>(t);
    a.at(t, 1) = normal(rng);
    a.at(t, 2) = 5.0f;
  }
  return a;
}

Dataset make_dataset() {
  Dataset d;
  for (int i = 0; i < 3; ++i) {
    Episode e;
    e.fs = 10;
    e.index = i;
    e.source = "norm.h5";
    e.actions = make_array(100 + 50 * i, static_cast<uint32_t>(i));
    d.episodes.push_back(e);
  }
  return d;
}

TEST(NormalizerTest, QuantileMatchesNumpyLinear) {
  // numpy.quantile(np.arange(101), [0.01, 0.99]) = [1, 99]; of np.arange(11): [0.1, 9.9].
  std::vector<float> v;
  for (int i = 100; i >= 0; --i) v.push_back(static_cast<float>(i));
  EXPECT_DOUBLE_EQ(quantile(v, 0.01), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 0.99), 99.0);
  std::vector<float> w = {10, 3, 7, 0, 1, 9, 2, 8, 5, 4, 6};
  EXPECT_NEAR(quantile(w, 0.01), 0.1, 1e-12);
  EXPECT_NEAR(quantile(w, 0.99), 9.9, 1e-12);
  EXPECT_NEAR(quantile(w, 0.5), 5.0, 1e-12);
  EXPECT_NEAR(quantile(w, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(quantile(w, 1.0), 10.0, 1e-12);
  // numpy.quantile([1, 2, 4, 8], 0.4) = 2 + 0.2 * 2 = 2.4
  std::vector<float> x = {8, 1, 4, 2};
  EXPECT_NEAR(quantile(x, 0.4), 2.4, 1e-6);
  std::vector<float> one = {3.5f};
  EXPECT_EQ(quantile(one, 0.99), 3.5);
  std::vector<float> empty;
  EXPECT_THROW(quantile(empty, 0.5), Error);
}

TEST(NormalizerTest, FitsOverAllFramesOfAllEpisodes) {
  Dataset d = make_dataset();
  Normalizer n = Normalizer::fit(d);
  EXPECT_EQ(n.dim(), 3);
  EXPECT_EQ(n.count(), 100 + 150 + 200);
  // Dim 0 values: 0..99, 0..149, 0..199 -> mean over all frames.
  double sum = 99 * 100 / 2 + 149 * 150 / 2 + 199 * 200 / 2;
  EXPECT_NEAR(n.mean()[0], sum / 450, 1e-9);
  EXPECT_EQ(n.low()[2], 5.0);
  EXPECT_EQ(n.high()[2], 5.0);
  EXPECT_EQ(n.stddev()[2], 0.0);
  std::vector<const Array2f*> arrays;
  for (const auto& e : d.episodes) arrays.push_back(&e.actions);
  Normalizer m = Normalizer::fit(arrays);
  EXPECT_EQ(m.to_json(), n.to_json());
}

TEST(NormalizerTest, ClippingQuantileRoundTripExactInsideRangeAndClipsOutside) {
  Dataset d = make_dataset();
  NormalizerOptions clipping;
  clipping.clip = true;
  Normalizer n = Normalizer::fit(d, clipping);
  Array2f a = d.episodes[2].actions;
  Array2f y = a;
  n.normalize(y);
  for (int64_t t = 0; t < y.rows; ++t) {
    for (int64_t c = 0; c < 3; ++c) {
      EXPECT_GE(y.at(t, c), -1.0f);
      EXPECT_LE(y.at(t, c), 1.0f);
    }
    EXPECT_EQ(y.at(t, 2), 0.0f) << "constant dimension must map to 0";
  }
  Array2f back = y;
  n.denormalize(back);
  int inside = 0, outside = 0;
  for (int64_t t = 0; t < a.rows; ++t) {
    for (int64_t c = 0; c < 2; ++c) {
      const double lo = n.low()[c], hi = n.high()[c];
      const double x = a.at(t, c);
      if (x >= lo && x <= hi) {
        ++inside;
        EXPECT_NEAR(back.at(t, c), x, 1e-5 * (hi - lo)) << "t=" << t << " c=" << c;
      } else {
        ++outside;
        EXPECT_FLOAT_EQ(y.at(t, c), x < lo ? -1.0f : 1.0f);
        EXPECT_NEAR(back.at(t, c), x < lo ? lo : hi, 1e-5 * (hi - lo));
      }
    }
    EXPECT_EQ(back.at(t, 2), 5.0f);
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(outside, 0);
}

TEST(NormalizerTest, QuantileEndpointsMapToPlusMinusOne) {
  Array2f a(101, 1);
  for (int64_t t = 0; t < 101; ++t) a.at(t, 0) = static_cast<float>(t);
  Normalizer n = Normalizer::fit(std::vector<const Array2f*>{&a});
  EXPECT_DOUBLE_EQ(n.low()[0], 1.0);
  EXPECT_DOUBLE_EQ(n.high()[0], 99.0);
  Array2f probe(3, 1);
  probe.at(0, 0) = 1.0f;
  probe.at(1, 0) = 50.0f;
  probe.at(2, 0) = 99.0f;
  n.normalize(probe);
  EXPECT_FLOAT_EQ(probe.at(0, 0), -1.0f);
  EXPECT_FLOAT_EQ(probe.at(1, 0), 0.0f);
  EXPECT_FLOAT_EQ(probe.at(2, 0), 1.0f);
}

TEST(NormalizerTest, MeanStdRoundTripAndConstantDim) {
  Dataset d = make_dataset();
  NormalizerOptions options;
  options.mode = NormMode::kMeanStd;
  Normalizer n = Normalizer::fit(d, options);
  Array2f a = d.episodes[1].actions;
  Array2f y = a;
  n.normalize(y);
  for (int64_t t = 0; t < y.rows; ++t) {
    EXPECT_EQ(y.at(t, 2), 0.0f) << "constant dimension: std floored, value at the mean";
  }
  n.denormalize(y);
  for (int64_t t = 0; t < a.rows; ++t) {
    for (int64_t c = 0; c < 3; ++c) EXPECT_NEAR(y.at(t, c), a.at(t, c), 1e-4);
  }
  // Over the fitted set, normalized values have mean 0 and std 1 per non-constant dim.
  double sum = 0, sq = 0;
  int64_t count = 0;
  for (const auto& e : d.episodes) {
    Array2f z = e.actions;
    n.normalize(z);
    for (int64_t t = 0; t < z.rows; ++t) {
      sum += z.at(t, 1);
      sq += z.at(t, 1) * z.at(t, 1);
      ++count;
    }
  }
  EXPECT_NEAR(sum / count, 0.0, 1e-5);
  EXPECT_NEAR(sq / count, 1.0, 1e-4);
}

TEST(NormalizerTest, WorksOnRawBuffers) {
  Dataset d = make_dataset();
  Normalizer n = Normalizer::fit(d);
  Array2f a = d.episodes[0].actions;
  std::vector<float> buffer = a.values;
  n.normalize(buffer.data(), a.rows);
  n.normalize(a);
  EXPECT_EQ(buffer, a.values);
}

TEST(NormalizerTest, JsonRoundTripAndFile) {
  Dataset d = make_dataset();
  NormalizerOptions options;
  options.low_quantile = 0.05;
  options.high_quantile = 0.95;
  Normalizer n = Normalizer::fit(d, options);
  Json j = n.to_json();
  EXPECT_EQ(j.at("format"), "trajcat.normalizer");
  EXPECT_EQ(j.at("mode"), "quantile");
  Normalizer m = Normalizer::from_json(Json::parse(j.dump()));
  EXPECT_EQ(m.low(), n.low());
  EXPECT_EQ(m.high(), n.high());
  EXPECT_EQ(m.mean(), n.mean());
  EXPECT_EQ(m.stddev(), n.stddev());
  EXPECT_EQ(m.options().low_quantile, 0.05);
  EXPECT_EQ(m.count(), n.count());

  testing::ScratchDir dir;
  n.save(dir.file("norm.json"));
  Normalizer loaded = Normalizer::load(dir.file("norm.json"));
  EXPECT_EQ(loaded.to_json(), j);
}

TEST(NormalizerTest, CorruptedJsonIsAnErrorNamingTheField) {
  Normalizer n = Normalizer::fit(make_dataset());
  const Json good = n.to_json();
  auto expect_error = [](const Json& j, const std::string& needle) {
    try {
      Normalizer::from_json(j);
      ADD_FAILURE() << "no error for " << j.dump();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  for (const char* key : {"format", "version", "mode", "dim", "count", "low", "high", "mean", "std",
                          "epsilon", "low_quantile", "high_quantile"}) {
    Json j = good;
    j.erase(key);
    expect_error(j, std::string("'") + key + "'");
  }
  Json j = good;
  j["low"] = Json::array({1.0, 2.0});
  expect_error(j, "'low' has 2 values");
  j = good;
  j["high"][1] = "x";
  expect_error(j, "high[1]");
  j = good;
  j["mode"] = "minmax";
  expect_error(j, "minmax");
  j = good;
  j["std"][0] = -1.0;
  expect_error(j, "negative");
  j = good;
  j["low"][0] = 1e9;
  expect_error(j, "low 1000000000 > high");
  j = good;
  j["dim"] = "3";
  expect_error(j, "'dim' must be an integer");
  j = good;
  j["format"] = "other";
  expect_error(j, "format");
  expect_error(Json::array(), "object");

  testing::ScratchDir dir;
  write_file_atomic(dir.file("bad.json"), "{\"format\": \"trajcat.normalizer\", ");
  try {
    Normalizer::load(dir.file("bad.json"));
    ADD_FAILURE() << "no error for truncated file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
  write_file_atomic(dir.file("missing.json"), "{\"format\": \"trajcat.normalizer\"}");
  EXPECT_THROW(Normalizer::load(dir.file("missing.json")), Error);
  EXPECT_THROW(Normalizer::load(dir.file("absent.json")), Error);
}

TEST(NormalizerTest, BadInputsAreErrors) {
  Dataset empty;
  EXPECT_THROW(Normalizer::fit(empty), Error);
  Dataset d = make_dataset();
  d.episodes[1].actions.at(7, 1) = std::nanf("");
  try {
    Normalizer::fit(d);
    ADD_FAILURE() << "no error for NaN";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("norm.h5 episode 1 step 7 dimension 1 is NaN"),
              std::string::npos)
        << e.what();
  }
  d = make_dataset();
  d.episodes[2].actions = Array2f(4, 2);
  EXPECT_THROW(Normalizer::fit(d), Error);
  NormalizerOptions bad;
  bad.low_quantile = 0.9;
  bad.high_quantile = 0.1;
  EXPECT_THROW(Normalizer::fit(make_dataset(), bad), Error);
  Normalizer n = Normalizer::fit(make_dataset());
  Array2f wrong(2, 5);
  EXPECT_THROW(n.normalize(wrong), Error);
  Normalizer unfitted;
  Array2f any(2, 3);
  EXPECT_THROW(unfitted.normalize(any), Error);
  EXPECT_THROW(parse_norm_mode("zscore"), Error);
}

}  // namespace
}  // namespace trajcat::data

namespace trajcat::data {
namespace {

TEST(NormalizerClip, UnclippedQuantileRoundTripsValuesBeyondTheRange) {
  Array2f fit_values(101, 1);
  for (int i = 0; i <= 100; ++i) fit_values.at(i, 0) = static_cast<float>(i);
  NormalizerOptions o;
  o.clip = false;
  const Normalizer n = Normalizer::fit(std::vector<const Array2f*>{&fit_values}, o);
  Array2f x(3, 1);
  x.at(0, 0) = -50.0f;
  x.at(1, 0) = 50.0f;
  x.at(2, 0) = 250.0f;
  Array2f y = x;
  n.normalize(y);
  EXPECT_LT(y.at(0, 0), -1.0f);  // beyond q01 → below −1, not clipped
  EXPECT_GT(y.at(2, 0), 1.0f);
  n.denormalize(y);
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(y.at(r, 0), x.at(r, 0), 1e-3);
  // The setting travels with the statistics; older JSON without it means clipping.
  const Normalizer back = Normalizer::from_json(n.to_json());
  EXPECT_FALSE(back.options().clip);
  nlohmann::json old = n.to_json();
  old.erase("clip");
  EXPECT_TRUE(Normalizer::from_json(old).options().clip);
  Normalizer clipped = Normalizer::from_json(old);
  Array2f z = x;
  clipped.normalize(z);
  EXPECT_FLOAT_EQ(z.at(2, 0), 1.0f);
  // with_clip switches the setting and keeps the statistics.
  EXPECT_FALSE(clipped.with_clip(false).options().clip);
  EXPECT_EQ(clipped.with_clip(false).low(), clipped.low());
}

TEST(NormalizerClip, DefaultFitIsUnclippedAndScaleIsTheAffineSlope) {
  Dataset d = make_dataset();
  const Normalizer n = Normalizer::fit(d);
  EXPECT_FALSE(n.options().clip);
  Array2f a = d.episodes[2].actions;
  Array2f y = a;
  n.normalize(y);
  Array2f back = y;
  n.denormalize(back);
  const std::vector<double> scale = n.scale();
  ASSERT_EQ(scale.size(), 3u);
  EXPECT_EQ(scale[2], 0.0);  // constant dimension
  int outside = 0;
  for (int64_t t = 0; t < a.rows; ++t) {
    for (int64_t c = 0; c < 2; ++c) {
      const double lo = n.low()[c], hi = n.high()[c], x = a.at(t, c);
      if (x < lo || x > hi) ++outside;
      EXPECT_NEAR(y.at(t, c), (x - lo) * scale[c] - 1.0, 1e-5);
      EXPECT_NEAR(back.at(t, c), x, 1e-5 * (hi - lo)) << "t=" << t << " c=" << c;
    }
  }
  EXPECT_GT(outside, 0);  // the fitted range leaves 2 % out: those values pass through too
}

}  // namespace
}  // namespace trajcat::data
