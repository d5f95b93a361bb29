// The codec benchmark runner: sweep parsing, metrics on test-local codecs with known errors,
// outputs, resume and its mismatch check, per-row failures, and every registered codec.

#include "trajcat/eval/codec_benchmark.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/resample.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using testing::ScratchDir;

/// Test-local codecs. "ident": the chunk itself (N·D numbers). "mean": the per-dimension mean of
/// the chunk (D numbers), decoded as a constant. "fussy": like ident but refuses rates below 15.
class TestCodec final : public codec::ActionCodec {
 public:
  TestCodec(std::string name, nlohmann::json options)
      : name_(std::move(name)), options_(std::move(options)) {}
  std::string name() const override { return name_; }
  nlohmann::json options() const override { return options_; }
  std::string label() const override {
    return options_.contains("k") ? name_ + " k=" + options_["k"].dump() : name_;
  }
  void fit(data::ChunkSampler& chunks, const codec::FitOptions&) override {
    dim_ = chunks.dataset().action_dim();
    ++fits;
  }
  bool fitted() const override { return dim_ > 0; }
  int64_t action_dim() const override { return dim_; }
  codec::Code encode(const data::Array2f& chunk, double fs) const override {
    if (name_ == "fussy" && fs < 15) fail("fussy codec: rate {} Hz is too low", fs);
    codec::Code c;
    if (name_ == "mean") {
      c.values.assign(static_cast<size_t>(chunk.cols), 0.0f);
      for (int64_t t = 0; t < chunk.rows; ++t) {
        for (int64_t d = 0; d < chunk.cols; ++d) c.values[d] += chunk.at(t, d) / chunk.rows;
      }
      c.shape = {chunk.cols};
    } else {
      c.values = chunk.values;
      c.shape = {chunk.rows, chunk.cols};
    }
    return c;
  }
  data::Array2f decode(const codec::Code& code, double, int64_t n) const override {
    data::Array2f out(n, dim_);
    for (int64_t t = 0; t < n; ++t) {
      for (int64_t d = 0; d < dim_; ++d) {
        out.at(t, d) = name_ == "mean" ? code.values[d] : code.values[t * dim_ + d];
      }
    }
    return out;
  }
  double code_size(double, int64_t n) const override {
    return static_cast<double>(name_ == "mean" ? dim_ : n * dim_);
  }
  bool discrete() const override { return false; }

  static inline int fits = 0;

 protected:
  void save_state(CheckpointWriter&) const override {}

 private:
  std::string name_;
  nlohmann::json options_;
  int64_t dim_ = 0;
};

/// Smooth 2-D motion, episodes of 60 steps at 20 Hz (3 s).
data::Dataset synthetic(int episodes, int first_index) {
  data::Dataset ds;
  ds.source = "synthetic";
  for (int e = 0; e < episodes; ++e) {
    data::Episode ep;
    ep.fs = 20.0;
    ep.index = first_index + e;
    ep.source = "synthetic";
    ep.actions = data::Array2f(60, 2);
    for (int t = 0; t < 60; ++t) {
      double s = t / 20.0;
      ep.actions.at(t, 0) = static_cast<float>(std::sin(1.3 * s + e));
      ep.actions.at(t, 1) = static_cast<float>(0.5 * std::cos(0.7 * s) * (1 + 0.2 * e));
    }
    ds.episodes.push_back(ep);
  }
  return ds;
}

BenchmarkOptions test_options(const std::string& out) {
  BenchmarkOptions o;
  o.rates = {10, 20};
  o.codecs = {{"ident", nlohmann::json::object(), "", ""}, {"mean", {{"k", 1}}, "k", ""}};
  o.out_dir = out;
  o.timing_repeats = 3;
  o.quiet = true;
  o.make_codec = [](const std::string& name, const nlohmann::json& options) {
    return std::make_unique<TestCodec>(name, options);
  };
  o.load_codec = [](const std::string& path) -> std::unique_ptr<codec::ActionCodec> {
    // Test codecs carry no state beyond D = 2; reading the file proves it is there.
    read_file(path);
    std::string stem = fs::path(path).stem().string();
    auto c = std::make_unique<TestCodec>(
        stem.rfind("mean", 0) == 0 ? "mean" : "ident",
        stem.rfind("mean", 0) == 0 ? nlohmann::json{{"k", 1}} : nlohmann::json::object());
    data::ChunkSampler sampler(synthetic(1, 0));
    c->fit(sampler, {});
    --TestCodec::fits;
    return c;
  };
  return o;
}

TEST(CodecBenchmarkTest, ParsesSweeps) {
  auto v = parse_sweep("bspline:control_points=4,8,16");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[1].name, "bspline");
  EXPECT_EQ(v[1].options, (nlohmann::json{{"control_points", 8}}));
  EXPECT_EQ(v[1].knob_text(), "control_points=8");

  v = parse_sweep("cat:num_latents=2,4:preset=tiny:lambda=0.5");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].options,
            (nlohmann::json{{"num_latents", 2}, {"preset", "tiny"}, {"lambda", 0.5}}));
  EXPECT_EQ(v[0].knob, "num_latents");

  v = parse_sweep("raw");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].options, nlohmann::json::object());
  EXPECT_EQ(v[0].knob_text(), "");
  v = parse_sweep("dct:coefficients=6");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].knob_text(), "coefficients=6");

  EXPECT_THROW(parse_sweep(""), Error);
  EXPECT_THROW(parse_sweep("dct:coefficients"), Error);
  EXPECT_THROW(parse_sweep("dct:coefficients=2,,4"), Error);
  EXPECT_THROW(parse_sweep("cat:num_latents=2,4:preset=a,b"), Error);
  EXPECT_THROW(parse_sweep("dct:coefficients=2:coefficients=4"), Error);
}

TEST(CodecBenchmarkTest, DefaultSweeps) {
  auto values = [](const std::vector<CodecVariant>& v) {
    std::vector<int> out;
    for (const auto& x : v) out.push_back(x.options.at(x.knob).get<int>());
    return out;
  };
  EXPECT_EQ(values(default_sweep("cat")), (std::vector<int>{2, 4, 6, 8}));
  EXPECT_EQ(values(default_sweep("fast")), (std::vector<int>{2, 5, 10, 20, 50}));
  EXPECT_EQ(values(default_sweep("bspline")), (std::vector<int>{4, 6, 8, 12, 16}));
  EXPECT_EQ(values(default_sweep("vq")), (std::vector<int>{1, 2, 4, 8}));
  EXPECT_EQ(values(default_sweep("dct")), (std::vector<int>{2, 4, 8, 12, 16}));
  EXPECT_EQ(default_sweep("raw").size(), 1u);
  EXPECT_THROW(default_sweep("nope"), Error);
}

TEST(CodecBenchmarkTest, MetricsOutputsAndResume) {
  ScratchDir dir;
  std::string out = dir.file("bench");
  BenchmarkDataset ds{"synth", synthetic(3, 0), synthetic(1, 3)};
  BenchmarkOptions o = test_options(out);
  TestCodec::fits = 0;
  BenchmarkResult r = run_codec_benchmark({ds}, o);
  EXPECT_EQ(TestCodec::fits, 2);
  ASSERT_EQ(r.rows.size(), 4u);
  // Order: rate, then codec.
  EXPECT_EQ(r.rows[0].fs, 10);
  EXPECT_EQ(r.rows[0].codec, "ident");
  EXPECT_EQ(r.rows[1].codec, "mean");
  EXPECT_EQ(r.rows[2].fs, 20);

  // 20 Hz: N = 20, stride 10, a 60-step episode → starts 0, 10, 20, 30, 40.
  const BenchmarkRow& ident = r.rows[2];
  EXPECT_TRUE(ident.error.empty()) << ident.error;
  EXPECT_EQ(ident.steps, 20);
  EXPECT_EQ(ident.chunks, 5);
  EXPECT_EQ(ident.values, 5 * 20 * 2);
  EXPECT_DOUBLE_EQ(ident.size_per_chunk, 40);
  EXPECT_DOUBLE_EQ(ident.size_per_s, 40);
  EXPECT_DOUBLE_EQ(ident.nominal_size, 40);
  // Exact reconstruction: no error against the actions, but NMSE compares with the clipped
  // normalized actions (eval-recon's definition), and this test episode leaves the training range.
  EXPECT_EQ(ident.nmse, 0.0);
  EXPECT_GT(ident.nmse_clipped, 0.0);
  EXPECT_EQ(ident.mae, 0.0);
  EXPECT_EQ(ident.max_abs, 0.0);
  EXPECT_GT(ident.encode_ms, 0.0);
  EXPECT_GT(ident.decode_ms, 0.0);
  EXPECT_EQ(ident.knob, "");
  // 10 Hz: N = 10, 30 steps after resampling (floor(59/2)+1), starts 0, 5, ..., 20.
  EXPECT_EQ(r.rows[0].steps, 10);
  EXPECT_EQ(r.rows[0].chunks, 5);
  EXPECT_DOUBLE_EQ(r.rows[0].size_per_s, 20);

  // "mean" at 20 Hz against a hand computation with the training-set normalizer.
  data::Dataset train;
  for (double fs : {10.0, 20.0}) {
    for (const auto& e : ds.train.episodes) train.episodes.push_back(data::resample(e, fs));
  }
  data::Normalizer norm = data::Normalizer::fit(train);
  double sq = 0, sq_unclipped = 0, abs_sum = 0, max_abs = 0;
  int64_t count = 0;
  bool clipped = false;
  const data::Array2f& a = ds.test.episodes[0].actions;
  for (int start = 0; start <= 40; start += 10) {
    for (int d = 0; d < 2; ++d) {
      double mean = 0;
      for (int t = 0; t < 20; ++t) mean += a.at(start + t, d) / 20.0f;
      mean = static_cast<float>(mean);
      double scale = 2.0 / (norm.high()[d] - norm.low()[d]);
      auto n = [&](double x) { return (x - norm.low()[d]) * scale - 1; };
      for (int t = 0; t < 20; ++t) {
        double x = a.at(start + t, d);
        double err = static_cast<float>(mean) - x;
        double target = std::clamp(n(x), -1.0, 1.0);
        clipped = clipped || target != n(x);
        sq += (n(static_cast<float>(mean)) - target) * (n(static_cast<float>(mean)) - target);
        sq_unclipped += err * scale * err * scale;
        abs_sum += std::abs(err);
        max_abs = std::max(max_abs, std::abs(err));
        ++count;
      }
    }
  }
  const BenchmarkRow& mean = r.rows[3];
  EXPECT_EQ(mean.label, "mean k=1");
  EXPECT_EQ(mean.knob, "k=1");
  EXPECT_DOUBLE_EQ(mean.size_per_chunk, 2);
  ASSERT_TRUE(clipped);  // the test episode leaves the training range: the two NMSEs differ
  EXPECT_NEAR(mean.nmse_clipped, sq / count, 1e-4 * sq / count);
  EXPECT_NEAR(mean.nmse, sq_unclipped / count, 1e-4 * sq_unclipped / count);
  EXPECT_NE(mean.nmse_clipped, mean.nmse);
  EXPECT_NEAR(mean.mae, abs_sum / count, 1e-5);
  EXPECT_NEAR(mean.max_abs, max_abs, 1e-5);
  EXPECT_GT(mean.nmse_clipped, 0.01);

  for (const char* f :
       {"results.csv", "results.md", "results.json", "rd.png", "bench.log", "codecs/ident.codec",
        "codecs/ident.json", "codecs/mean_k=1.codec", "codecs/mean_k=1.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  std::string md = read_file(out + "/results.md");
  EXPECT_NE(md.find("| synth | 20 | mean | k=1 | 2 | 2 |"), std::string::npos) << md;
  auto json = nlohmann::json::parse(read_file(out + "/results.json"));
  EXPECT_EQ(json["results"].size(), 4u);
  EXPECT_EQ(json["results"][3]["label"], "mean k=1");
  std::string csv = read_file(out + "/results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(read_file(out + "/rd.png").substr(1, 3), "PNG");

  // Resume: nothing refitted, same numbers.
  BenchmarkResult again = run_codec_benchmark({ds}, o);
  EXPECT_EQ(TestCodec::fits, 2);
  ASSERT_EQ(again.rows.size(), 4u);
  EXPECT_TRUE(again.rows[3].reused);
  EXPECT_DOUBLE_EQ(again.rows[3].nmse_clipped, mean.nmse_clipped);
  EXPECT_NE(read_file(out + "/bench.log").find("reusing"), std::string::npos);

  // Other fit settings with the same out_dir: an error naming the file, nothing overwritten.
  BenchmarkOptions other = o;
  other.rates = {10, 20, 40};
  try {
    run_codec_benchmark({ds}, other);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ident.codec' was fitted with other settings"),
              std::string::npos)
        << e.what();
  }
}

TEST(CodecBenchmarkTest, SeveralDatasets) {
  ScratchDir dir;
  BenchmarkDataset a{"set a", synthetic(2, 0), synthetic(1, 2)};
  BenchmarkDataset b{"b", synthetic(3, 0), synthetic(2, 3)};
  BenchmarkOptions o = test_options(dir.file("bench"));
  o.rates = {20};
  BenchmarkResult r = run_codec_benchmark({a, b}, o);
  ASSERT_EQ(r.rows.size(), 4u);
  EXPECT_EQ(r.rows[0].dataset, "set a");
  EXPECT_EQ(r.rows[1].dataset, "set a");
  EXPECT_EQ(r.rows[2].dataset, "b");
  EXPECT_EQ(r.rows[2].chunks, 10);  // two test episodes × 5 windows
  EXPECT_TRUE(r.plot_error.empty()) << r.plot_error;
  EXPECT_TRUE(fs::exists(dir.file("bench/codecs/set_a/ident.codec")));
  EXPECT_TRUE(fs::exists(dir.file("bench/codecs/b/mean_k=1.codec")));
  EXPECT_FALSE(fs::exists(dir.file("bench/codecs/b/ident.work")));  // empty work dir removed
  BenchmarkResult twice = run_codec_benchmark({a, b}, o);
  EXPECT_TRUE(twice.rows[3].reused);
  // Dataset names must differ.
  EXPECT_THROW(run_codec_benchmark({a, a}, o), Error);
}

TEST(CodecBenchmarkTest, FailedRowsAndCaps) {
  ScratchDir dir;
  BenchmarkDataset ds{"synth", synthetic(2, 0), synthetic(2, 2)};
  BenchmarkOptions o = test_options(dir.file("bench"));
  o.codecs = {{"fussy", nlohmann::json::object(), "", ""},
              {"ident", nlohmann::json::object(), "", ""}};
  o.max_test_windows = 3;
  o.plot = false;
  BenchmarkResult r = run_codec_benchmark({ds}, o);
  ASSERT_EQ(r.rows.size(), 4u);
  EXPECT_NE(r.rows[0].error.find("too low"), std::string::npos);  // fussy @ 10 Hz
  EXPECT_TRUE(r.rows[1].error.empty());
  EXPECT_EQ(r.rows[1].chunks, 3);
  EXPECT_TRUE(r.rows[2].error.empty());  // fussy @ 20 Hz works
  EXPECT_FALSE(fs::exists(dir.file("bench/rd.png")));
  EXPECT_NE(read_file(dir.file("bench/results.md")).find("failed: fussy codec"), std::string::npos);
  // In JSON a failed row's measurements are null, not zeros that read as a perfect codec.
  const nlohmann::json failed = r.rows[0].to_json();
  EXPECT_TRUE(failed["nmse"].is_null()) << failed.dump();
  EXPECT_TRUE(failed["mae"].is_null()) << failed.dump();
  EXPECT_FALSE(failed["error"].get<std::string>().empty());
  EXPECT_TRUE(r.rows[1].to_json()["nmse"].is_number());
}

TEST(CodecBenchmarkTest, RejectsBadArguments) {
  ScratchDir dir;
  BenchmarkDataset ds{"synth", synthetic(2, 0), synthetic(1, 2)};
  BenchmarkOptions o = test_options(dir.file("bench"));
  BenchmarkOptions bad = o;
  bad.rates = {10, -1};
  EXPECT_THROW(run_codec_benchmark({ds}, bad), Error);
  bad = o;
  bad.rates = {10, 10};
  EXPECT_THROW(run_codec_benchmark({ds}, bad), Error);
  bad = o;
  bad.codecs.clear();
  EXPECT_THROW(run_codec_benchmark({ds}, bad), Error);
  bad = o;
  bad.codecs.push_back(bad.codecs[0]);  // duplicate label
  EXPECT_THROW(run_codec_benchmark({ds}, bad), Error);
  BenchmarkDataset empty{"e", synthetic(2, 0), data::Dataset{}};
  EXPECT_THROW(run_codec_benchmark({empty}, o), Error);
  EXPECT_THROW(run_codec_benchmark({}, o), Error);
  // The registry rejects unknown names before any work.
  bad = o;
  bad.make_codec = nullptr;
  bad.codecs = {{"no-such-codec", nlohmann::json::object(), "", ""}};
  EXPECT_THROW(run_codec_benchmark({ds}, bad), Error);
  EXPECT_FALSE(fs::exists(dir.file("bench")));
}

TEST(CodecBenchmarkTest, EveryRegisteredCodec) {
  ScratchDir dir;
  BenchmarkDataset ds{"synth", synthetic(3, 0), synthetic(1, 3)};
  BenchmarkOptions o;
  o.rates = {10, 20};
  o.out_dir = dir.file("bench");
  o.timing_repeats = 3;
  o.quiet = true;
  o.fit.steps = 20;
  o.fit.batch = 8;
  o.fit.threads = 1;
  o.plot = false;
  for (const std::string& name : codec::codec_names()) {
    if (name == "cat") continue;  // CAT's fit is minutes; covered by its own tests
    std::vector<CodecVariant> sweep = default_sweep(name);
    o.codecs.push_back(sweep[sweep.size() / 2]);
  }
  ASSERT_FALSE(o.codecs.empty());
  BenchmarkResult r = run_codec_benchmark({ds}, o);
  ASSERT_EQ(r.rows.size(), 2 * o.codecs.size());
  for (const BenchmarkRow& row : r.rows) {
    EXPECT_TRUE(row.error.empty()) << row.label << " @ " << row.fs << ": " << row.error;
    EXPECT_GT(row.size_per_chunk, 0) << row.label;
    EXPECT_TRUE(std::isfinite(row.nmse_clipped)) << row.label;
    EXPECT_LT(row.nmse_clipped, 0.5) << row.label << " @ " << row.fs;
    if (row.codec == "raw") {
      EXPECT_LT(row.nmse_clipped, 1e-3);
    }
  }
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(o.out_dir + "/codecs")) {
    files += entry.path().extension() == ".codec" ? 1 : 0;
  }
  EXPECT_EQ(files, o.codecs.size());
}

}  // namespace
}  // namespace trajcat::eval
