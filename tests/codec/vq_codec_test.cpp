// The VQ codec: token shapes and ranges at several rates, training lowers the reconstruction
// error, malformed token streams decode without crashing, and save/load gives identical output.

#include "trajcat/codec/vq_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "support/test_support.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
// The registry hooks of src/codec/codec_factories.h (src/ is not on the tests' include path).
std::unique_ptr<ActionCodec> make_vq_codec(const nlohmann::json& options);
std::unique_ptr<ActionCodec> load_vq_codec(const CheckpointReader& reader);
namespace {

constexpr int64_t kDim = 3;
// Tiny model, batch 32: the reconstruction plateaus near NMSE 0.35 for ~300 steps, then drops
// (measured on this data: 0.055 held out after 500 steps, 0.019 after 1000). About 10 s.
constexpr int64_t kTrainSteps = 500;
const double kRates[] = {10.0, 16.7, 25.0, 50.0};

/// Smooth 3-D trajectories (sums of two slow sinusoids per dimension), 3 s episodes at each of
/// the test rates.
data::Dataset synthetic_dataset(uint32_t seed, int episodes_per_rate) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  data::Dataset ds;
  ds.source = "synthetic";
  for (double fs : kRates) {
    for (int e = 0; e < episodes_per_rate; ++e) {
      data::Episode ep;
      ep.fs = fs;
      ep.index = static_cast<int64_t>(ds.episodes.size());
      ep.actions = data::Array2f(static_cast<int64_t>(std::lround(3.0 * fs)), kDim);
      for (int d = 0; d < kDim; ++d) {
        const float f1 = 0.2f + 0.5f * u(rng), f2 = 0.5f + 0.7f * u(rng);
        const float p1 = 6.28f * u(rng), p2 = 6.28f * u(rng);
        const float a1 = 0.5f + u(rng), a2 = 0.3f * u(rng), offset = u(rng) - 0.5f;
        for (int64_t t = 0; t < ep.actions.rows; ++t) {
          const float s = static_cast<float>(static_cast<double>(t) / fs);
          ep.actions.at(t, d) =
              offset + a1 * std::sin(6.2832f * f1 * s + p1) + a2 * std::sin(6.2832f * f2 * s + p2);
        }
      }
      ds.episodes.push_back(std::move(ep));
    }
  }
  return ds;
}

VqCodecOptions tiny_options() {
  VqCodecOptions o;
  o.tokens = 4;
  o.quantizers = 3;
  o.codebook_size = 32;
  o.dim = 4;
  o.d_model = 32;
  o.heads = 2;
  o.layers = 1;
  o.lr = 3e-3;
  o.warmup = 10;
  return o;
}

FitOptions fit_options(int64_t steps) {
  FitOptions f;
  f.steps = steps;
  f.batch = 32;
  f.seed = 5;
  f.threads = 1;  // these tensors gain nothing from a second thread on shared cores
  f.quiet = true;
  return f;
}

/// Normalized MSE over every full 1 s window (stride N/2) of `ds`: Σ (â − a)² / Σ (a − mean)²,
/// mean per dimension over those windows.
double nmse(const ActionCodec& codec, const data::Dataset& ds) {
  double err = 0.0, sum[kDim] = {0, 0, 0}, sq[kDim] = {0, 0, 0};
  int64_t count = 0;
  for (const auto& ep : ds.episodes) {
    const int64_t n = std::lround(ep.fs);
    for (int64_t start = 0; start + n <= ep.num_frames(); start += std::max<int64_t>(1, n / 2)) {
      data::Chunk c = data::extract_chunk(ep, start, n);
      data::Array2f back = codec.decode(codec.encode(c.actions, ep.fs), ep.fs, n);
      for (int64_t t = 0; t < n; ++t) {
        for (int64_t d = 0; d < kDim; ++d) {
          const double a = c.actions.at(t, d), b = back.at(t, d);
          err += (a - b) * (a - b);
          sum[d] += a;
          sq[d] += a * a;
        }
      }
      count += n;
    }
  }
  double var = 0.0;
  for (int d = 0; d < kDim; ++d) var += sq[d] - sum[d] * sum[d] / static_cast<double>(count);
  return err / var;
}

class VqCodecTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    train_ = new data::Dataset(synthetic_dataset(1, 6));
    held_out_ = new data::Dataset(synthetic_dataset(2, 2));
    data::ChunkSampler untrained_chunks(*train_, {}, 3);
    untrained_ = new VqCodec(tiny_options());
    untrained_->fit(untrained_chunks, fit_options(1));
  }
  /// The codec after kTrainSteps steps, trained on first use: ctest runs every test in its own
  /// process, so only the test that measures learning pays for it (about 20 s); the others use
  /// the 1-step codec, whose shapes, formats and errors are the same.
  static const VqCodec& trained() {
    if (trained_ == nullptr) {
      data::ChunkSampler chunks(*train_, {}, 3);
      trained_ = new VqCodec(tiny_options());
      trained_->fit(chunks, fit_options(kTrainSteps));
    }
    return *trained_;
  }
  static void TearDownTestSuite() {
    delete trained_;
    delete untrained_;
    delete held_out_;
    delete train_;
  }

  static data::Dataset* train_;
  static data::Dataset* held_out_;
  static VqCodec* untrained_;
  static VqCodec* trained_;
};

data::Dataset* VqCodecTest::train_ = nullptr;
data::Dataset* VqCodecTest::held_out_ = nullptr;
VqCodec* VqCodecTest::untrained_ = nullptr;
VqCodec* VqCodecTest::trained_ = nullptr;

TEST_F(VqCodecTest, TokensHaveShapeAndRangeAtEveryRate) {
  const VqCodec& vq = *untrained_;
  EXPECT_EQ(vq.name(), "vq");
  EXPECT_TRUE(vq.discrete());
  EXPECT_TRUE(vq.fitted());
  EXPECT_EQ(vq.action_dim(), kDim);
  EXPECT_EQ(vq.label(), "vq L=4 Q=3x32");
  for (size_t i = 0; i < std::size(kRates); ++i) {
    const double fs = kRates[i];
    const int64_t n = std::lround(fs);
    const data::Episode& ep = held_out_->episodes[2 * i];
    ASSERT_EQ(ep.fs, fs);
    data::Chunk c = data::extract_chunk(ep, 0, n);
    Code code = vq.encode(c.actions, fs);
    EXPECT_TRUE(code.discrete());
    EXPECT_EQ(code.shape, (std::vector<int64_t>{3, 4})) << fs << " Hz";
    ASSERT_EQ(code.size(), 12);
    EXPECT_EQ(vq.code_size(fs, n), 12.0);
    for (int32_t token : code.tokens) {
      EXPECT_GE(token, 0);
      EXPECT_LT(token, 32);
    }
    for (int64_t m : {n, 2 * n, int64_t{1}}) {
      data::Array2f back = vq.decode(code, fs, m);
      EXPECT_EQ(back.rows, m);
      EXPECT_EQ(back.cols, kDim);
      for (float v : back.values) EXPECT_TRUE(std::isfinite(v));
    }
    // The same window decodes at another rate.
    data::Array2f at50 = vq.decode(code, 50.0, 50);
    EXPECT_EQ(at50.rows, 50);
  }
}

TEST_F(VqCodecTest, TrainingLowersReconstructionError) {
  const double before = nmse(*untrained_, *held_out_);
  const double after = nmse(trained(), *held_out_);
  const double train_after = nmse(trained(), *train_);
  std::printf("VQ held-out NMSE: untrained %.4f, trained (%ld steps) %.4f; training set %.4f\n",
              before, static_cast<long>(kTrainSteps), after, train_after);
  const auto& t = trained().training();
  std::printf("VQ codebook perplexity per level: %s, fit %.1f s\n", t["perplexity"].dump().c_str(),
              t["wall_s"].get<double>());
  EXPECT_LT(after, 0.2 * before);
  EXPECT_LT(after, 0.2);
}

TEST_F(VqCodecTest, MalformedTokenStreamsDecodeWithoutThrowing) {
  const VqCodec& vq = *untrained_;
  Code garbage;
  garbage.tokens = {-7, 1 << 30, 31, 32, -1, 5, 2'000'000'000, 0, 3, -2'000'000'000, 9, 12};
  garbage.shape = {99};  // ignored
  Code empty;            // no tokens: every level absent
  Code short_code;
  short_code.tokens = {1, 2, 3};
  Code long_code;
  long_code.tokens = std::vector<int32_t>(100, 7);
  for (const Code* code : {&garbage, &empty, &short_code, &long_code}) {
    data::Array2f back = vq.decode(*code, 25.0, 25);
    EXPECT_EQ(back.rows, 25);
    for (float v : back.values) EXPECT_TRUE(std::isfinite(v));
  }
  // Clamping: an id past the end decodes like the last codeword.
  Code clamped = garbage, explicit_ids = garbage;
  clamped.tokens[1] = 1 << 30;
  explicit_ids.tokens = {0, 31, 31, 31, 0, 5, 31, 0, 3, 0, 9, 12};
  EXPECT_EQ(vq.decode(clamped, 25.0, 25).values, vq.decode(explicit_ids, 25.0, 25).values);
  // A prefix of the levels (coarse stream) differs from the full code but decodes.
  data::Chunk c = data::extract_chunk(held_out_->episodes[0], 0, 10);
  Code full = vq.encode(c.actions, 10.0);
  Code coarse = full;
  coarse.tokens.resize(4);
  EXPECT_NE(vq.decode(full, 10.0, 10).values, vq.decode(coarse, 10.0, 10).values);

  Code continuous;
  continuous.values = {0.5f, 1.0f};
  EXPECT_THROW(vq.decode(continuous, 25.0, 25), Error);
  EXPECT_THROW(vq.decode(full, 0.0, 25), Error);
  EXPECT_THROW(vq.decode(full, 25.0, 0), Error);
}

TEST_F(VqCodecTest, SaveLoadGivesIdenticalCodesAndDecodes) {
  CheckpointWriter writer;
  untrained_->save_state(writer);
  CheckpointReader reader = CheckpointReader::from_bytes(writer.serialize(), "vq-in-memory");
  std::unique_ptr<ActionCodec> loaded = load_vq_codec(reader);
  ASSERT_TRUE(loaded->fitted());
  EXPECT_EQ(loaded->name(), "vq");
  EXPECT_EQ(loaded->options(), untrained_->options());
  EXPECT_EQ(loaded->action_dim(), kDim);
  for (const auto& ep : held_out_->episodes) {
    const int64_t n = std::lround(ep.fs);
    data::Chunk c = data::extract_chunk(ep, 1, n);
    Code a = untrained_->encode(c.actions, ep.fs);
    Code b = loaded->encode(c.actions, ep.fs);
    EXPECT_EQ(a.tokens, b.tokens);
    EXPECT_EQ(untrained_->decode(a, ep.fs, n).values, loaded->decode(b, ep.fs, n).values);
  }
  // Through a file written by ActionCodec::save().
  testing::ScratchDir dir;
  untrained_->save(dir.file("vq.codec"));
  std::unique_ptr<ActionCodec> from_file =
      load_vq_codec(CheckpointReader::open(dir.file("vq.codec")));
  data::Chunk c = data::extract_chunk(held_out_->episodes[3], 0, 17);
  EXPECT_EQ(from_file->encode(c.actions, 16.7).tokens, untrained_->encode(c.actions, 16.7).tokens);
  // The loaded codec saves the same bytes again.
  CheckpointWriter again;
  static_cast<VqCodec&>(*loaded).save_state(again);
  EXPECT_EQ(again.serialize(), writer.serialize());
}

TEST_F(VqCodecTest, BadArgumentsThrow) {
  VqCodec unfitted(tiny_options());
  data::Array2f chunk(10, kDim, 0.1f);
  EXPECT_FALSE(unfitted.fitted());
  EXPECT_THROW(unfitted.encode(chunk, 10.0), Error);
  EXPECT_THROW(unfitted.decode(Code{}, 10.0, 10), Error);
  CheckpointWriter writer;
  EXPECT_THROW(unfitted.save_state(writer), Error);

  EXPECT_THROW(untrained_->encode(chunk, 0.0), Error);
  EXPECT_THROW(untrained_->encode(chunk, std::nan("")), Error);
  EXPECT_THROW(untrained_->encode(data::Array2f(10, 2), 10.0), Error);
  EXPECT_THROW(untrained_->encode(data::Array2f(0, kDim), 10.0), Error);
  chunk.at(3, 1) = std::nanf("");
  EXPECT_THROW(untrained_->encode(chunk, 10.0), Error);
}

TEST(VqCodecOptionsTest, JsonRoundTripAndValidation) {
  VqCodecOptions o = VqCodecOptions::from_json({{"tokens", 6}, {"quantizers", 2}});
  EXPECT_EQ(o.tokens, 6);
  EXPECT_EQ(o.quantizers, 2);
  EXPECT_EQ(o.codebook_size, 256);
  EXPECT_EQ(VqCodecOptions::from_json(o.to_json()).to_json(), o.to_json());
  EXPECT_THROW(VqCodecOptions::from_json({{"bogus", 1}}), Error);
  EXPECT_THROW(VqCodecOptions::from_json({{"tokens", 0}}), Error);
  EXPECT_THROW(VqCodecOptions::from_json({{"tokens", "four"}}), Error);
  EXPECT_THROW(VqCodecOptions::from_json({{"codebook_size", 1}}), Error);
  EXPECT_THROW(VqCodecOptions::from_json({{"d_model", 30}, {"heads", 4}}), Error);
  EXPECT_THROW(VqCodecOptions::from_json(nlohmann::json::array()), Error);
  auto codec = make_vq_codec({{"tokens", 2}});
  EXPECT_EQ(codec->options()["tokens"], 2);
  EXPECT_EQ(codec->code_size(30.0, 30), 2.0 * 4.0);
}

TEST(VqCodecLoadTest, RejectsOtherCheckpoints) {
  CheckpointWriter writer;
  writer.put_json("something", {{"a", 1}});
  CheckpointReader reader = CheckpointReader::from_bytes(writer.serialize(), "other");
  EXPECT_THROW(load_vq_codec(reader), Error);
  CheckpointWriter bad;
  bad.put_json("vq.config",
               {{"format", "trajcat.vq"}, {"options", {{"tokens", 4}}}, {"action_dim", 3}});
  bad.put_json("vq.normalizer", {{"bogus", true}});
  bad.put_blob("vq.model", "not an archive");
  EXPECT_THROW(load_vq_codec(CheckpointReader::from_bytes(bad.serialize(), "bad")), Error);
}

}  // namespace
}  // namespace trajcat::codec
