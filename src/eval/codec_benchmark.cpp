#include "trajcat/eval/codec_benchmark.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/progress.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/resample.h"

namespace trajcat::eval {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

nlohmann::json parse_value(const std::string& text) {
  nlohmann::json v = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return v.is_discarded() ? nlohmann::json(text) : v;
}

std::string value_text(const nlohmann::json& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

/// A file name from a label: letters, digits and . _ = - kept, anything else '_'.
std::string file_stem(const std::string& label) {
  std::string out;
  for (char c : label) {
    bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                c == '.' || c == '_' || c == '=' || c == '-';
    out += keep ? c : '_';
  }
  return out.empty() ? std::string("codec") : out;
}

/// FNV-1a over the training actions and rates: enough to notice other data on resume.
std::string fingerprint(const data::Dataset& dataset) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 1099511628211ull;
    }
  };
  for (const data::Episode& e : dataset.episodes) {
    mix(&e.fs, sizeof e.fs);
    int64_t shape[2] = {e.actions.rows, e.actions.cols};
    mix(shape, sizeof shape);
    mix(e.actions.values.data(), e.actions.values.size() * sizeof(float));
    for (int64_t d = 0; d < e.action_dim(); ++d) {
      int kind = static_cast<int>(e.kind(d));
      mix(&kind, sizeof kind);
    }
  }
  return fmt::format("{:016x}", h);
}

/// Appends timestamped lines to out_dir/bench.log and mirrors them on the terminal.
class RunLog {
 public:
  RunLog(const std::string& path, bool quiet) : out_(path, std::ios::app), quiet_(quiet) {
    TRAJCAT_CHECK(out_.good(), "cannot open '{}' for appending", path);
  }
  void line(const std::string& text) {
    std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    out_ << stamp << " " << text << "\n";
    out_.flush();
    if (!quiet_) spdlog::info("{}", text);
  }

 private:
  std::ofstream out_;
  bool quiet_;
};

/// The quantile normalizer's linear map in double, without clipping: y = (x − low_d) · scale_d − 1
/// with scale_d = 2 / (high_d − low_d); dimensions it treats as constant map to 0.
struct ErrorScale {
  std::vector<double> low, scale;
  explicit ErrorScale(const data::Normalizer& normalizer) : low(normalizer.low()) {
    for (int64_t d = 0; d < normalizer.dim(); ++d) {
      double range =
          normalizer.high()[static_cast<size_t>(d)] - normalizer.low()[static_cast<size_t>(d)];
      scale.push_back(range > normalizer.options().epsilon ? 2.0 / range : 0.0);
    }
  }
  double normalized(double x, int64_t d) const {
    const auto i = static_cast<size_t>(d);
    return scale[i] == 0.0 ? 0.0 : (x - low[i]) * scale[i] - 1.0;
  }
};

/// Test windows of one dataset at one rate (see the header).
struct TestSet {
  double fs = 0.0;
  int64_t steps = 0;
  std::vector<data::Chunk> chunks;
};

TestSet make_test_set(const data::Dataset& test, double fs, const data::ChunkSpec& spec,
                      int64_t max_windows) {
  TestSet set;
  set.fs = fs;
  set.steps = spec.steps_at(fs);
  const int64_t n = set.steps;
  const int64_t stride = std::max<int64_t>(1, n / 2);
  std::vector<data::Chunk> all;
  for (size_t e = 0; e < test.episodes.size(); ++e) {
    data::Episode episode = data::resample(test.episodes[e], fs);
    const int64_t last_start = std::max<int64_t>(0, episode.num_frames() - n);
    for (int64_t start = 0; start <= last_start; start += stride) {
      data::Chunk c = data::extract_chunk(episode, start, n);
      c.episode = static_cast<int64_t>(e);
      all.push_back(std::move(c));
    }
  }
  if (max_windows > 0 && static_cast<int64_t>(all.size()) > max_windows) {
    const auto total = static_cast<int64_t>(all.size());
    for (int64_t i = 0; i < max_windows; ++i) {
      set.chunks.push_back(std::move(all[static_cast<size_t>(i * total / max_windows)]));
    }
  } else {
    set.chunks = std::move(all);
  }
  return set;
}

/// Median wall-clock milliseconds per call of `call(i)` (i cycles over `count` inputs).
template <typename F>
double median_ms(int repeats, int64_t count, F&& call) {
  int64_t next = 0;
  auto one = [&] {
    call(next);
    next = (next + 1) % count;
  };
  one();  // warm-up (lazy initialization, caches)
  one();
  auto start = Clock::now();
  one();
  const double first = seconds_since(start);
  const int64_t inner = std::clamp<int64_t>(
      static_cast<int64_t>(std::ceil(0.5e-3 / std::max(first, 1e-9))), 1, 10000);
  std::vector<double> samples;
  for (int r = 0; r < std::max(1, repeats); ++r) {
    auto t0 = Clock::now();
    for (int64_t i = 0; i < inner; ++i) one();
    samples.push_back(seconds_since(t0) * 1e3 / static_cast<double>(inner));
  }
  std::nth_element(samples.begin(), samples.begin() + static_cast<long>(samples.size() / 2),
                   samples.end());
  return samples[samples.size() / 2];
}

/// Measures one fitted codec on one test set; fills the metric fields of `row`.
void measure(const codec::ActionCodec& codec, const TestSet& set, const ErrorScale& norm,
             int repeats, bool quiet, BenchmarkRow& row) {
  const int64_t D = codec.action_dim();
  row.steps = set.steps;
  row.discrete = codec.discrete();
  row.nominal_size = codec.code_size(set.fs, set.steps);
  double sq = 0.0, sq_unclipped = 0.0, abs_sum = 0.0, max_abs = 0.0, size_sum = 0.0;
  int64_t values = 0;
  std::vector<codec::Code> codes;  // of the timed windows
  std::vector<size_t> timed;       // up to 8 evenly spaced windows
  const size_t every = std::max<size_t>(1, set.chunks.size() / 8);
  ProgressLine progress(fmt::format("eval {} @ {:g} Hz", row.label, set.fs),
                        static_cast<int64_t>(set.chunks.size()));
  for (size_t i = 0; i < set.chunks.size(); ++i) {
    const data::Chunk& chunk = set.chunks[i];
    TRAJCAT_CHECK(chunk.actions.cols == D, "{}: test data have {} action dimensions, codec has {}",
                  row.label, chunk.actions.cols, D);
    codec::Code code = codec.encode(chunk.actions, set.fs);
    data::Array2f back = codec.decode(code, set.fs, set.steps);
    TRAJCAT_CHECK(back.rows == set.steps && back.cols == D,
                  "{}: decode returned [{}, {}], expected [{}, {}]", row.label, back.rows,
                  back.cols, set.steps, D);
    size_sum += static_cast<double>(code.size());
    for (int64_t t = 0; t < set.steps; ++t) {
      if (!chunk.mask[static_cast<size_t>(t)]) continue;
      for (int64_t d = 0; d < D; ++d) {
        const double x = chunk.actions.at(t, d), x_hat = back.at(t, d);
        const double err = x_hat - x;
        const double target = std::clamp(norm.normalized(x, d), -1.0, 1.0);
        const double n = norm.normalized(x_hat, d) - target;
        const double n_unclipped = err * norm.scale[static_cast<size_t>(d)];
        sq += n * n;
        sq_unclipped += n_unclipped * n_unclipped;
        abs_sum += std::abs(err);
        max_abs = std::max(max_abs, std::abs(err));
        ++values;
      }
    }
    if (codes.size() < 8 && i % every == 0) {
      codes.push_back(std::move(code));
      timed.push_back(i);
    }
    if (!quiet) progress.update(static_cast<int64_t>(i + 1));
  }
  if (!quiet) progress.finish();
  TRAJCAT_CHECK(values > 0, "{} at {:g} Hz: no test step to compare", row.label, set.fs);
  row.chunks = static_cast<int64_t>(set.chunks.size());
  row.values = values;
  row.nmse_clipped = sq / static_cast<double>(values);
  row.nmse = sq_unclipped / static_cast<double>(values);
  row.mae = abs_sum / static_cast<double>(values);
  row.max_abs = max_abs;
  row.size_per_chunk = size_sum / static_cast<double>(set.chunks.size());
  row.size_per_s = row.size_per_chunk / (static_cast<double>(set.steps) / set.fs);
  const auto count = static_cast<int64_t>(timed.size());
  row.encode_ms = median_ms(repeats, count, [&](int64_t i) {
    codec::Code c = codec.encode(set.chunks[timed[static_cast<size_t>(i)]].actions, set.fs);
    (void)c;
  });
  row.decode_ms = median_ms(repeats, count, [&](int64_t i) {
    data::Array2f a = codec.decode(codes[static_cast<size_t>(i)], set.fs, set.steps);
    (void)a;
  });
}

using MakeCodec =
    std::function<std::unique_ptr<codec::ActionCodec>(const std::string&, const nlohmann::json&)>;
using LoadCodec = std::function<std::unique_ptr<codec::ActionCodec>(const std::string&)>;

/// The codec factories of the options, or the registry's.
std::pair<MakeCodec, LoadCodec> factories(const BenchmarkOptions& options) {
  MakeCodec make = options.make_codec ? options.make_codec
                                      : [](const std::string& name, const nlohmann::json& o) {
                                          return codec::make_codec(name, o);
                                        };
  LoadCodec load = options.load_codec ? options.load_codec : [](const std::string& path) {
    return codec::load_codec(path);
  };
  return {make, load};
}

/// A file variant's codec: loaded, with the variant's options (if any) set as its inference
/// options.
std::unique_ptr<codec::ActionCodec> load_file_variant(const LoadCodec& load,
                                                      const CodecVariant& variant) {
  std::unique_ptr<codec::ActionCodec> codec = load(variant.file);
  if (!variant.options.empty()) codec->set_inference_options(variant.options);
  return codec;
}

void check_inputs(const std::vector<BenchmarkDataset>& datasets, const BenchmarkOptions& options) {
  TRAJCAT_CHECK(!datasets.empty(), "codec benchmark: no dataset");
  TRAJCAT_CHECK(!options.rates.empty(), "codec benchmark: no rate");
  TRAJCAT_CHECK(!options.codecs.empty(), "codec benchmark: no codec");
  TRAJCAT_CHECK(!options.out_dir.empty(), "codec benchmark: no output directory");
  for (double fs : options.rates) {
    TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "codec benchmark: rate {} Hz is not positive", fs);
    TRAJCAT_CHECK(std::count(options.rates.begin(), options.rates.end(), fs) == 1,
                  "codec benchmark: rate {:g} Hz given twice", fs);
  }
  std::set<std::string> names;
  for (const BenchmarkDataset& ds : datasets) {
    TRAJCAT_CHECK(!ds.train.episodes.empty(),
                  "codec benchmark: dataset '{}' has no training episode", ds.name);
    TRAJCAT_CHECK(!ds.test.episodes.empty(), "codec benchmark: dataset '{}' has no test episode",
                  ds.name);
    TRAJCAT_CHECK(ds.train.action_dim() == ds.test.action_dim(),
                  "codec benchmark: dataset '{}': training actions have {} dimensions, test "
                  "actions {}",
                  ds.name, ds.train.action_dim(), ds.test.action_dim());
    TRAJCAT_CHECK(names.insert(ds.name).second, "codec benchmark: dataset name '{}' given twice",
                  ds.name);
  }
  data::ChunkSpec spec;
  spec.window_s = options.window_s;
  for (double fs : options.rates) spec.steps_at(fs);  // checks window × rate ≥ 1 step
}

/// The last `depth` components of `path` ("g1-10k/cat.ckpt" for depth 2; all when fewer).
std::string path_tail(const std::string& path, size_t depth) {
  std::vector<std::string> parts;
  for (const auto& part : fs::path(path).lexically_normal()) parts.push_back(part.string());
  fs::path tail;
  for (size_t k = parts.size() > depth ? parts.size() - depth : 0; k < parts.size(); ++k) {
    tail /= parts[k];
  }
  return tail.string();
}

/// The shortest tail of `files[i]` that none of the other `files` ends with: the file name,
/// or with as many of its directories as it takes ("g1-10k/cat.ckpt").
std::string distinguishing_tail(const std::vector<std::string>& files, size_t i) {
  for (size_t depth = 1;; ++depth) {
    const std::string mine = path_tail(files[i], depth);
    bool shared = false;
    for (size_t j = 0; j < files.size(); ++j) {
      shared = shared || (j != i && path_tail(files[j], depth) == mine);
    }
    if (!shared || mine == path_tail(files[i], depth + 1)) return mine;  // unique, or whole
  }
}

/// Every variant built once before any work: its label, distinct. A codec file is
/// "<label> (file)", or "<label> (file <name>)" when several files share a codec label (a
/// pretrained and a fine-tuned tokenizer, say), with as much of their paths as tells them
/// apart ("(file g1-10k/cat.ckpt)").
std::vector<std::string> variant_labels(const BenchmarkOptions& options) {
  auto [make, load] = factories(options);
  std::vector<std::string> codec_labels;
  for (const CodecVariant& v : options.codecs) {
    codec_labels.push_back(
        (v.file.empty() ? make(v.name, v.options) : load_file_variant(load, v))->label());
  }
  std::vector<std::string> labels;
  for (size_t i = 0; i < options.codecs.size(); ++i) {
    const CodecVariant& v = options.codecs[i];
    std::string label = codec_labels[i];
    if (!v.file.empty()) {
      std::vector<std::string> same;  // files with this codec label; `mine` is v's index
      size_t mine = 0;
      for (size_t j = 0; j < options.codecs.size(); ++j) {
        if (options.codecs[j].file.empty() || codec_labels[j] != codec_labels[i]) continue;
        if (j == i) mine = same.size();
        same.push_back(options.codecs[j].file);
      }
      label += same.size() > 1 ? " (file " + distinguishing_tail(same, mine) + ")" : " (file)";
    }
    TRAJCAT_CHECK(std::find(labels.begin(), labels.end(), label) == labels.end(),
                  "codec benchmark: two variants are both '{}'", label);
    labels.push_back(label);
  }
  return labels;
}

void create_directory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  TRAJCAT_CHECK(fs::is_directory(dir), "cannot create output directory '{}': {}", dir,
                ec.message());
}

/// One dataset ready to measure on: the mixed-rate training union, the error scale fitted on
/// it, the test windows per rate and where its codec files go.
struct PreparedDataset {
  data::Dataset train;
  std::unique_ptr<ErrorScale> scale;
  std::vector<TestSet> tests;
  std::string fingerprint;
  std::string codec_dir;
};

PreparedDataset prepare_dataset(const BenchmarkDataset& ds, const BenchmarkOptions& options,
                                bool several, RunLog& log) {
  PreparedDataset p;
  p.train.source = ds.train.source;
  p.train.format = ds.train.format;
  for (double fs : options.rates) {
    for (const data::Episode& e : ds.train.episodes)
      p.train.episodes.push_back(data::resample(e, fs));
  }
  data::NormalizerOptions norm_options;
  norm_options.mode = data::NormMode::kQuantile;
  p.scale = std::make_unique<ErrorScale>(data::Normalizer::fit(p.train, norm_options));
  data::ChunkSpec spec;
  spec.window_s = options.window_s;
  for (double fs : options.rates) {
    p.tests.push_back(make_test_set(ds.test, fs, spec, options.max_test_windows));
    log.line(fmt::format("{}: {:g} Hz: N = {}, {} test window(s)", ds.name, fs,
                         p.tests.back().steps, p.tests.back().chunks.size()));
  }
  p.fingerprint = fingerprint(ds.train);
  p.codec_dir = options.out_dir + "/codecs" + (several ? "/" + file_stem(ds.name) : "");
  create_directory(p.codec_dir);
  log.line(
      fmt::format("{}: training set {} episode(s) × {} rate(s) = {} frames; test {} episode(s)",
                  ds.name, ds.train.episodes.size(), options.rates.size(), p.train.num_frames(),
                  ds.test.episodes.size()));
  return p;
}

/// What a variant's fit depends on: a codec file is reused only when this matches its .json.
nlohmann::json fit_key(const CodecVariant& variant, const BenchmarkDataset& ds,
                       const PreparedDataset& p, const BenchmarkOptions& options) {
  return {{"codec", variant.name},
          {"options", variant.options},
          {"dataset", ds.name},
          {"train_fingerprint", p.fingerprint},
          {"train_episodes", ds.train.episodes.size()},
          {"rates", options.rates},
          {"window_s", options.window_s},
          {"steps", options.fit.steps},
          {"batch", options.fit.batch},
          {"seed", options.fit.seed},
          {"max_chunks", options.fit.max_chunks}};
}

/// True when stem.codec exists and was fitted as `key` says; an error when it was fitted
/// otherwise (the user decides whether to throw away a possibly expensive fit).
bool reusable_fit(const std::string& stem, const nlohmann::json& key) {
  if (!fs::exists(stem + ".codec")) return false;
  TRAJCAT_CHECK(fs::exists(stem + ".json"),
                "'{}.codec' exists without its '{}.json' (fit description); remove it or "
                "choose another output directory",
                stem, stem);
  nlohmann::json stored = nlohmann::json::parse(read_file(stem + ".json"), nullptr,
                                                /*allow_exceptions=*/false);
  TRAJCAT_CHECK(!stored.is_discarded() && stored == key,
                "'{}.codec' was fitted with other settings ({}.json: {} vs now {}); remove "
                "it or choose another output directory",
                stem, stem, stored.is_discarded() ? "unreadable" : stored.dump(), key.dump());
  return true;
}

/// Fits `variant` on the training union, saves it as stem.codec with its fit description.
std::unique_ptr<codec::ActionCodec> fit_variant(const CodecVariant& variant,
                                                const PreparedDataset& p,
                                                const BenchmarkOptions& options,
                                                const std::string& stem, const nlohmann::json& key,
                                                BenchmarkRow& base) {
  auto codec = factories(options).first(variant.name, variant.options);
  data::ChunkSpec spec;
  spec.window_s = options.window_s;
  data::ChunkSampler sampler(p.train, spec, options.fit.seed);
  codec::FitOptions fit = options.fit;
  fit.quiet = fit.quiet || options.quiet;
  const bool own_work_dir = fit.work_dir.empty();
  std::error_code ec;
  if (own_work_dir) {
    fit.work_dir = stem + ".work";
    fs::create_directories(fit.work_dir, ec);
  }
  auto start = Clock::now();
  codec->fit(sampler, fit);
  base.fit_s = seconds_since(start);
  if (own_work_dir && fs::is_empty(fit.work_dir, ec)) fs::remove(fit.work_dir, ec);
  codec->save(stem + ".codec");
  write_file_atomic(stem + ".json", key.dump(2) + "\n");
  return codec;
}

/// Where a variant's fit is kept and what it depends on.
struct FitPlace {
  std::string stem;  ///< codec_dir/<label>: .codec, .json, .work
  nlohmann::json key;
  bool reuse = false;  ///< stem.codec holds this very fit
};

/// The variant's codec: its file measured as is, a matching earlier fit reused, or fitted now.
/// Fills the row fields every rate shares.
std::unique_ptr<codec::ActionCodec> obtain_codec(const CodecVariant& variant,
                                                 const std::string& label, size_t index,
                                                 const BenchmarkDataset& ds,
                                                 const PreparedDataset& p, const FitPlace& place,
                                                 const BenchmarkOptions& options, RunLog& log,
                                                 BenchmarkRow& base) {
  const std::string progress =
      fmt::format("{}: {} [{}/{}]", ds.name, label, index + 1, options.codecs.size());
  const std::string& stem = place.stem;
  const nlohmann::json& key = place.key;
  const bool resume = place.reuse;
  std::unique_ptr<codec::ActionCodec> codec;
  if (!variant.file.empty()) {
    codec = load_file_variant(factories(options).second, variant);
    base.reused = true;
    base.codec = codec->name();
    base.options = codec->options();
    base.knob = label;
    log.line(fmt::format("{}: measuring the fitted file {}", progress, variant.file));
  } else if (resume) {
    codec = factories(options).second(stem + ".codec");
    base.reused = true;
    log.line(fmt::format("{}: reusing {}.codec", progress, stem));
  } else {
    log.line(progress + ": fitting");
    codec = fit_variant(variant, p, options, stem, key, base);
    log.line(
        fmt::format("{}: {}: fitted in {:.2f} s → {}.codec", ds.name, label, base.fit_s, stem));
  }
  TRAJCAT_CHECK(codec->action_dim() == ds.test.action_dim(),
                "{}: codec has {} action dimensions, the data {}", label, codec->action_dim(),
                ds.test.action_dim());
  return codec;
}

/// One row per rate for a variant: measured, or the error that stopped it.
void measure_variant(const codec::ActionCodec* codec, const std::string& failure,
                     const BenchmarkRow& base, const PreparedDataset& p,
                     const BenchmarkOptions& options, RunLog& log,
                     std::vector<BenchmarkRow>& rows) {
  for (const TestSet& t : p.tests) {
    BenchmarkRow row = base;
    row.fs = t.fs;
    row.steps = t.steps;
    row.error = failure;
    if (codec != nullptr) {
      try {
        measure(*codec, t, *p.scale, options.timing_repeats, options.quiet, row);
        log.line(fmt::format(
            "{}: {} @ {:g} Hz: size {:.4g}/chunk ({:.4g}/s), nmse {:.4g}, mae {:.4g}, max "
            "{:.4g}, encode {:.3g} ms, decode {:.3g} ms",
            row.dataset, row.label, t.fs, row.size_per_chunk, row.size_per_s, row.nmse, row.mae,
            row.max_abs, row.encode_ms, row.decode_ms));
      } catch (const Error& e) {
        row.error = e.what();
        log.line(
            fmt::format("{}: {} @ {:g} Hz: FAILED: {}", row.dataset, row.label, t.fs, e.what()));
      }
    }
    rows.push_back(row);
  }
}

/// Every variant on one dataset; a variant that cannot be fitted or loaded gets failed rows.
void benchmark_dataset(const BenchmarkDataset& ds, const BenchmarkOptions& options,
                       const std::vector<std::string>& labels, bool several, RunLog& log,
                       std::vector<BenchmarkRow>& rows) {
  const PreparedDataset p = prepare_dataset(ds, options, several, log);
  for (size_t v = 0; v < options.codecs.size(); ++v) {
    const CodecVariant& variant = options.codecs[v];
    BenchmarkRow base;
    base.dataset = ds.name;
    base.codec = variant.name;
    base.label = labels[v];
    base.knob = variant.knob_text();
    base.options = variant.options;
    FitPlace place;
    place.stem = p.codec_dir + "/" + file_stem(labels[v]);
    place.key = fit_key(variant, ds, p, options);
    // A codec file fitted otherwise stops the run (outside the per-variant failure handling).
    place.reuse = variant.file.empty() && reusable_fit(place.stem, place.key);
    std::unique_ptr<codec::ActionCodec> codec;
    std::string failure;
    try {
      codec = obtain_codec(variant, labels[v], v, ds, p, place, options, log, base);
    } catch (const Error& e) {
      failure = e.what();
      log.line(fmt::format("{}: {}: FAILED: {}", ds.name, labels[v], failure));
    }
    measure_variant(codec.get(), failure, base, p, options, log, rows);
  }
}

/// Rows: dataset, then rate as given, then codec order.
void sort_rows(std::vector<BenchmarkRow>& rows, const std::vector<BenchmarkDataset>& datasets,
               const BenchmarkOptions& options, const std::vector<std::string>& labels) {
  auto key = [&](const BenchmarkRow& r) {
    size_t d = 0;
    while (d < datasets.size() && datasets[d].name != r.dataset) ++d;
    auto f = std::find(options.rates.begin(), options.rates.end(), r.fs);
    auto l = std::find(labels.begin(), labels.end(), r.label);
    return std::make_tuple(d, f - options.rates.begin(), l - labels.begin());
  };
  std::stable_sort(rows.begin(), rows.end(),
                   [&](const BenchmarkRow& a, const BenchmarkRow& b) { return key(a) < key(b); });
}

}  // namespace

std::string CodecVariant::knob_text() const {
  if (knob.empty() || !options.contains(knob)) return "";
  return knob + "=" + value_text(options.at(knob));
}

std::vector<CodecVariant> default_sweep(const std::string& codec) {
  auto sweep = [&](const std::string& knob, std::vector<int> values) {
    std::vector<CodecVariant> out;
    for (int v : values) out.push_back({codec, {{knob, v}}, knob, ""});
    return out;
  };
  if (codec == "raw") return {CodecVariant{"raw", nlohmann::json::object(), "", ""}};
  if (codec == "dct") return sweep("coefficients", {2, 4, 8, 12, 16});
  if (codec == "bspline") return sweep("control_points", {4, 6, 8, 12, 16});
  if (codec == "fast") return sweep("scale", {2, 5, 10, 20, 50});
  if (codec == "vq") return sweep("quantizers", {1, 2, 4, 8});
  if (codec == "cat") return sweep("num_latents", {2, 4, 6, 8});
  fail(
      "no default sweep for codec '{}' (known: raw, dct, bspline, fast, vq, cat); give one with "
      "--sweep {}:KNOB=V1,V2,...",
      codec, codec);
}

std::vector<CodecVariant> parse_sweep(const std::string& text) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    size_t colon = text.find(':', start);
    parts.push_back(
        text.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  const std::string& name = parts[0];
  TRAJCAT_CHECK(!name.empty(), "sweep '{}': expected name[:key=v1,v2,...][:key=value]...", text);
  nlohmann::json fixed = nlohmann::json::object();
  std::string knob;
  std::vector<nlohmann::json> values;
  for (size_t i = 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (p.empty()) continue;
    size_t eq = p.find('=');
    TRAJCAT_CHECK(eq != std::string::npos && eq > 0 && eq + 1 < p.size(),
                  "sweep '{}': '{}' is not key=value[,value...]", text, p);
    std::string key = p.substr(0, eq);
    std::vector<nlohmann::json> list;
    size_t s = eq + 1;
    while (true) {
      size_t comma = p.find(',', s);
      std::string item = p.substr(s, comma == std::string::npos ? std::string::npos : comma - s);
      TRAJCAT_CHECK(!item.empty(), "sweep '{}': empty value for '{}'", text, key);
      list.push_back(parse_value(item));
      if (comma == std::string::npos) break;
      s = comma + 1;
    }
    TRAJCAT_CHECK(!fixed.contains(key) && key != knob, "sweep '{}': '{}' given twice", text, key);
    if (list.size() == 1) {
      fixed[key] = list[0];
    } else {
      TRAJCAT_CHECK(knob.empty(),
                    "sweep '{}': only one key may have several values ('{}' and "
                    "'{}' do)",
                    text, knob, key);
      knob = key;
      values = list;
    }
  }
  std::vector<CodecVariant> out;
  if (knob.empty()) {
    // A single value of one key still names the knob for the tables.
    std::string k = fixed.size() == 1 ? fixed.begin().key() : std::string();
    out.push_back({name, fixed, k, ""});
    return out;
  }
  for (const nlohmann::json& v : values) {
    nlohmann::json options = fixed;
    options[knob] = v;
    out.push_back({name, options, knob, ""});
  }
  return out;
}

nlohmann::json BenchmarkRow::to_json() const {
  nlohmann::json j = {{"dataset", dataset},
                      {"fs", fs},
                      {"steps", steps},
                      {"codec", codec},
                      {"label", label},
                      {"knob", knob},
                      {"options", options},
                      {"discrete", discrete},
                      {"chunks", chunks},
                      {"values", values},
                      {"size_per_chunk", size_per_chunk},
                      {"nominal_size", nominal_size},
                      {"size_per_s", size_per_s},
                      {"nmse", nmse},
                      {"nmse_clipped", nmse_clipped},
                      {"mae", mae},
                      {"max_abs", max_abs},
                      {"encode_ms", encode_ms},
                      {"decode_ms", decode_ms},
                      {"fit_s", fit_s},
                      {"reused", reused}};
  if (!error.empty()) {
    // A failed row has no measurements: null, never a zero that reads as a perfect codec.
    j["error"] = error;
    for (const char* key : {"nmse", "nmse_clipped", "mae", "max_abs", "encode_ms", "decode_ms",
                            "size_per_chunk", "size_per_s"}) {
      j[key] = nullptr;
    }
  }
  return j;
}

BenchmarkResult run_codec_benchmark(const std::vector<BenchmarkDataset>& datasets,
                                    const BenchmarkOptions& options) {
  check_inputs(datasets, options);
  const std::vector<std::string> labels = variant_labels(options);
  create_directory(options.out_dir);
  RunLog log(options.out_dir + "/bench.log", options.quiet);
  log.line(fmt::format("bench-codecs start: {} dataset(s), rates {}, {} codec variant(s); {}",
                       datasets.size(), nlohmann::json(options.rates).dump(), options.codecs.size(),
                       options.run_info.dump()));
  BenchmarkResult result;
  for (const BenchmarkDataset& ds : datasets) {
    benchmark_dataset(ds, options, labels, datasets.size() > 1, log, result.rows);
  }
  sort_rows(result.rows, datasets, options, labels);
  result.plot_error = write_benchmark_report(datasets, options, result.rows);
  if (options.plot) {
    log.line(result.plot_error.empty() ? "wrote " + options.out_dir + "/rd.png"
                                       : "rd.png not written: " + result.plot_error);
  }
  log.line(fmt::format("bench-codecs done: {} row(s) → {}/results.md", result.rows.size(),
                       options.out_dir));
  return result;
}

}  // namespace trajcat::eval
