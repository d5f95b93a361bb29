#include "trajcat/eval/codec_benchmark.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <tuple>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/progress.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"
#include "trajcat/data/resample.h"
#include "trajcat/eval/line_plot.h"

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

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string md_cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out;
}

void write_plot(const std::vector<BenchmarkRow>& rows, const std::string& path,
                bool several_datasets) {
  std::vector<Panel> panels;
  std::map<std::pair<std::string, double>, size_t> panel_of;
  for (const BenchmarkRow& r : rows) {
    if (!r.error.empty()) continue;
    auto key = std::make_pair(r.dataset, r.fs);
    auto it = panel_of.find(key);
    if (it == panel_of.end()) {
      Panel p;
      p.title = several_datasets ? fmt::format("{} @ {:g} Hz", r.dataset, r.fs)
                                 : fmt::format("{:g} Hz", r.fs);
      p.xlabel = "code size per second of motion (numbers or tokens / s)";
      p.ylabel = "normalized MSE";
      p.log_x = p.log_y = true;
      it = panel_of.emplace(key, panels.size()).first;
      panels.push_back(p);
    }
    Panel& p = panels[it->second];
    // A measured file is its own series (one point), not part of its codec's sweep line.
    const std::string series = r.knob.find("(file)") != std::string::npos ? r.knob : r.codec;
    auto s = std::find_if(p.series.begin(), p.series.end(),
                          [&](const Series& x) { return x.name == series; });
    if (s == p.series.end()) {
      p.series.push_back({series, {}, {}});
      s = p.series.end() - 1;
    }
    s->x.push_back(r.size_per_s);
    // Exact codecs (raw: ~1e-17) would stretch the log axis over ten decades: floor them.
    constexpr double kFloor = 1e-7;
    if (r.nmse < kFloor) {
      p.ylabel = "normalized MSE (values below 1e-7 drawn at 1e-7)";
    }
    s->y.push_back(std::max(r.nmse, kFloor));
  }
  TRAJCAT_CHECK(!panels.empty(), "no successful result to plot");
  for (Panel& p : panels) {  // lines along increasing size
    for (Series& s : p.series) {
      std::vector<size_t> order(s.x.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return s.x[a] < s.x[b]; });
      Series sorted{s.name, {}, {}};
      for (size_t i : order) {
        sorted.x.push_back(s.x[i]);
        sorted.y.push_back(s.y[i]);
      }
      s = sorted;
    }
  }
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(panels.size()))));
  const int rows_n = (static_cast<int>(panels.size()) + columns - 1) / columns;
  write_line_plot_png(path, panels, "Codec rate-distortion (held-out windows)",
                      std::max(700, 560 * columns), std::max(500, 460 * rows_n + 40));
}

}  // namespace

std::string CodecVariant::knob_text() const {
  if (knob.empty() || !options.contains(knob)) return "";
  return knob + "=" + value_text(options.at(knob));
}

std::vector<CodecVariant> default_sweep(const std::string& codec) {
  auto sweep = [&](const std::string& knob, std::vector<int> values) {
    std::vector<CodecVariant> out;
    for (int v : values) out.push_back({codec, {{knob, v}}, knob});
    return out;
  };
  if (codec == "raw") return {CodecVariant{"raw", nlohmann::json::object(), ""}};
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
    out.push_back({name, fixed, k});
    return out;
  }
  for (const nlohmann::json& v : values) {
    nlohmann::json options = fixed;
    options[knob] = v;
    out.push_back({name, options, knob});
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
  if (!error.empty()) j["error"] = error;
  return j;
}

std::string benchmark_markdown(const std::vector<BenchmarkRow>& rows) {
  std::string out =
      "| dataset | rate (Hz) | codec | knob | size/chunk | size/s | NMSE | MAE | max abs | "
      "encode ms | decode ms |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const BenchmarkRow& r : rows) {
    std::string unit = r.discrete ? " tok" : "";
    if (!r.error.empty()) {
      out += fmt::format("| {} | {:g} | {} | {} | failed: {} | | | | | | |\n", md_cell(r.dataset),
                         r.fs, md_cell(r.codec), md_cell(r.knob.empty() ? "-" : r.knob),
                         md_cell(r.error));
      continue;
    }
    out += fmt::format(
        "| {} | {:g} | {} | {} | {:.4g}{} | {:.4g}{} | {:.3g} | {:.3g} | {:.3g} | {:.3g} | "
        "{:.3g} |\n",
        md_cell(r.dataset), r.fs, md_cell(r.codec), md_cell(r.knob.empty() ? "-" : r.knob),
        r.size_per_chunk, unit, r.size_per_s, unit, r.nmse, r.mae, r.max_abs, r.encode_ms,
        r.decode_ms);
  }
  return out;
}

std::string benchmark_csv(const std::vector<BenchmarkRow>& rows) {
  std::string out =
      "dataset,fs,steps,codec,label,knob,discrete,chunks,values,size_per_chunk,nominal_size,"
      "size_per_s,nmse,nmse_clipped,mae,max_abs,encode_ms,decode_ms,fit_s,reused,error\n";
  for (const BenchmarkRow& r : rows) {
    out += fmt::format(
        "{},{:.17g},{},{},{},{},{},{},{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},"
        "{:.17g},{:.17g},{:.17g},{:.17g},{},{}\n",
        csv_field(r.dataset), r.fs, r.steps, csv_field(r.codec), csv_field(r.label),
        csv_field(r.knob), r.discrete ? 1 : 0, r.chunks, r.values, r.size_per_chunk, r.nominal_size,
        r.size_per_s, r.nmse, r.nmse_clipped, r.mae, r.max_abs, r.encode_ms, r.decode_ms, r.fit_s,
        r.reused ? 1 : 0, csv_field(r.error));
  }
  return out;
}

BenchmarkResult run_codec_benchmark(const std::vector<BenchmarkDataset>& datasets,
                                    const BenchmarkOptions& options) {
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
                  "codec benchmark: dataset '{}' has no training "
                  "episode",
                  ds.name);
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
  auto make = options.make_codec ? options.make_codec
                                 : [](const std::string& name, const nlohmann::json& o) {
                                     return codec::make_codec(name, o);
                                   };
  auto load = options.load_codec ? options.load_codec
                                 : [](const std::string& path) { return codec::load_codec(path); };
  // Every variant must be constructible before any work; labels must be distinct.
  std::vector<std::string> labels;
  for (const CodecVariant& v : options.codecs) {
    auto codec = v.file.empty() ? make(v.name, v.options) : load(v.file);
    std::string label = codec->label() + (v.file.empty() ? "" : " (file)");
    TRAJCAT_CHECK(std::find(labels.begin(), labels.end(), label) == labels.end(),
                  "codec benchmark: two variants are both '{}'", label);
    labels.push_back(label);
  }

  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  TRAJCAT_CHECK(fs::is_directory(options.out_dir), "cannot create output directory '{}': {}",
                options.out_dir, ec.message());
  RunLog log(options.out_dir + "/bench.log", options.quiet);
  log.line(fmt::format("bench-codecs start: {} dataset(s), rates {}, {} codec variant(s); {}",
                       datasets.size(), nlohmann::json(options.rates).dump(), options.codecs.size(),
                       options.run_info.dump()));

  BenchmarkResult result;
  const bool several = datasets.size() > 1;
  for (const BenchmarkDataset& ds : datasets) {
    // Training set: the union of every training episode at every rate.
    data::Dataset train;
    train.source = ds.train.source;
    train.format = ds.train.format;
    for (double fs : options.rates) {
      for (const data::Episode& e : ds.train.episodes) {
        train.episodes.push_back(data::resample(e, fs));
      }
    }
    data::NormalizerOptions norm_options;
    norm_options.mode = data::NormMode::kQuantile;
    data::Normalizer normalizer = data::Normalizer::fit(train, norm_options);
    const ErrorScale scale(normalizer);
    std::vector<TestSet> tests;
    for (double fs : options.rates) {
      tests.push_back(make_test_set(ds.test, fs, spec, options.max_test_windows));
      log.line(fmt::format("{}: {:g} Hz: N = {}, {} test window(s)", ds.name, fs,
                           tests.back().steps, tests.back().chunks.size()));
    }
    const std::string print = fingerprint(ds.train);
    std::string codec_dir = options.out_dir + "/codecs" + (several ? "/" + file_stem(ds.name) : "");
    fs::create_directories(codec_dir, ec);
    TRAJCAT_CHECK(fs::is_directory(codec_dir), "cannot create '{}': {}", codec_dir, ec.message());
    log.line(
        fmt::format("{}: training set {} episode(s) × {} rate(s) = {} frames; test {} "
                    "episode(s)",
                    ds.name, ds.train.episodes.size(), options.rates.size(), train.num_frames(),
                    ds.test.episodes.size()));

    for (size_t v = 0; v < options.codecs.size(); ++v) {
      const CodecVariant& variant = options.codecs[v];
      const std::string& label = labels[v];
      const std::string stem = codec_dir + "/" + file_stem(label);
      nlohmann::json fit_key = {{"codec", variant.name},
                                {"options", variant.options},
                                {"dataset", ds.name},
                                {"train_fingerprint", print},
                                {"train_episodes", ds.train.episodes.size()},
                                {"rates", options.rates},
                                {"window_s", options.window_s},
                                {"steps", options.fit.steps},
                                {"batch", options.fit.batch},
                                {"seed", options.fit.seed},
                                {"max_chunks", options.fit.max_chunks}};
      BenchmarkRow base;
      base.dataset = ds.name;
      base.codec = variant.name;
      base.label = label;
      base.knob = variant.knob_text();
      base.options = variant.options;
      // Resume: a codec file is reused only when its fit description matches (else an error:
      // the user decides whether to throw away a possibly expensive fit).
      const bool resume = variant.file.empty() && fs::exists(stem + ".codec");
      if (resume) {
        TRAJCAT_CHECK(fs::exists(stem + ".json"),
                      "'{}.codec' exists without its '{}.json' (fit description); remove it or "
                      "choose another output directory",
                      stem, stem);
        nlohmann::json stored = nlohmann::json::parse(read_file(stem + ".json"), nullptr,
                                                      /*allow_exceptions=*/false);
        TRAJCAT_CHECK(!stored.is_discarded() && stored == fit_key,
                      "'{}.codec' was fitted with other settings ({}.json: {} vs now {}); remove "
                      "it or choose another output directory",
                      stem, stem, stored.is_discarded() ? "unreadable" : stored.dump(),
                      fit_key.dump());
      }
      std::unique_ptr<codec::ActionCodec> codec;
      try {
        if (!variant.file.empty()) {
          codec = load(variant.file);
          base.reused = true;
          base.codec = codec->name();
          base.options = codec->options();
          base.knob = codec->label() + " (file)";
          log.line(fmt::format("{}: {} [{}/{}]: measuring the fitted file {}", ds.name, label,
                               v + 1, options.codecs.size(), variant.file));
        } else if (resume) {
          codec = load(stem + ".codec");
          base.reused = true;
          log.line(fmt::format("{}: {} [{}/{}]: reusing {}.codec", ds.name, label, v + 1,
                               options.codecs.size(), stem));
        } else {
          log.line(
              fmt::format("{}: {} [{}/{}]: fitting", ds.name, label, v + 1, options.codecs.size()));
          codec = make(variant.name, variant.options);
          data::ChunkSampler sampler(train, spec, options.fit.seed);
          codec::FitOptions fit = options.fit;
          fit.quiet = fit.quiet || options.quiet;
          const bool own_work_dir = fit.work_dir.empty();
          if (own_work_dir) {
            fit.work_dir = stem + ".work";
            fs::create_directories(fit.work_dir, ec);
          }
          auto start = Clock::now();
          codec->fit(sampler, fit);
          base.fit_s = seconds_since(start);
          if (own_work_dir && fs::is_empty(fit.work_dir, ec)) fs::remove(fit.work_dir, ec);
          codec->save(stem + ".codec");
          write_file_atomic(stem + ".json", fit_key.dump(2) + "\n");
          log.line(fmt::format("{}: {}: fitted in {:.2f} s → {}.codec", ds.name, label, base.fit_s,
                               stem));
        }
        TRAJCAT_CHECK(codec->action_dim() == ds.test.action_dim(),
                      "{}: codec has {} action dimensions, the data {}", label, codec->action_dim(),
                      ds.test.action_dim());
      } catch (const Error& e) {
        log.line(fmt::format("{}: {}: FAILED: {}", ds.name, label, e.what()));
        for (const TestSet& t : tests) {
          BenchmarkRow row = base;
          row.fs = t.fs;
          row.steps = t.steps;
          row.error = e.what();
          result.rows.push_back(row);
        }
        continue;
      }
      for (const TestSet& t : tests) {
        BenchmarkRow row = base;
        row.fs = t.fs;
        row.steps = t.steps;
        try {
          measure(*codec, t, scale, options.timing_repeats, options.quiet, row);
          log.line(
              fmt::format("{}: {} @ {:g} Hz: size {:.4g}/chunk ({:.4g}/s), nmse {:.4g}, mae "
                          "{:.4g}, max {:.4g}, encode {:.3g} ms, decode {:.3g} ms",
                          ds.name, label, t.fs, row.size_per_chunk, row.size_per_s, row.nmse,
                          row.mae, row.max_abs, row.encode_ms, row.decode_ms));
        } catch (const Error& e) {
          row.error = e.what();
          log.line(fmt::format("{}: {} @ {:g} Hz: FAILED: {}", ds.name, label, t.fs, e.what()));
        }
        result.rows.push_back(row);
      }
    }
  }
  // Rows: dataset, then rate as given, then codec order (they were made codec by codec).
  std::stable_sort(result.rows.begin(), result.rows.end(),
                   [&](const BenchmarkRow& a, const BenchmarkRow& b) {
                     auto key = [&](const BenchmarkRow& r) {
                       size_t d = 0;
                       while (d < datasets.size() && datasets[d].name != r.dataset) ++d;
                       auto f = std::find(options.rates.begin(), options.rates.end(), r.fs);
                       auto l = std::find(labels.begin(), labels.end(), r.label);
                       return std::make_tuple(d, f - options.rates.begin(), l - labels.begin());
                     };
                     return key(a) < key(b);
                   });

  nlohmann::json rows = nlohmann::json::array();
  for (const BenchmarkRow& r : result.rows) rows.push_back(r.to_json());
  nlohmann::json config = {{"rates", options.rates},
                           {"window_s", options.window_s},
                           {"fit",
                            {{"steps", options.fit.steps},
                             {"batch", options.fit.batch},
                             {"seed", options.fit.seed},
                             {"max_chunks", options.fit.max_chunks},
                             {"threads", options.fit.threads}}},
                           {"max_test_windows", options.max_test_windows},
                           {"timing_repeats", options.timing_repeats},
                           {"run", options.run_info}};
  nlohmann::json variants = nlohmann::json::array();
  for (const CodecVariant& v : options.codecs) {
    variants.push_back({{"codec", v.name}, {"options", v.options}, {"knob", v.knob}});
  }
  config["codecs"] = variants;
  nlohmann::json sets = nlohmann::json::array();
  for (const BenchmarkDataset& ds : datasets) {
    sets.push_back({{"name", ds.name},
                    {"train_source", ds.train.source},
                    {"train_episodes", ds.train.episodes.size()},
                    {"test_source", ds.test.source},
                    {"test_episodes", ds.test.episodes.size()},
                    {"action_dim", ds.train.action_dim()}});
  }
  config["datasets"] = sets;
  nlohmann::json doc = {{"format", "trajcat.codec-benchmark"},
                        {"version", 1},
                        {"nmse",
                         "mean over real test steps and dimensions of (n(decoded) - n(actual))^2 "
                         "with n(x) = 2 (x - q01) / (q99 - q01) - 1, quantiles per dimension "
                         "over the training set at all rates, no clip (against the recorded "
                         "actions, eval-recon's definition); nmse_clipped: against "
                         "clip(n(actual), -1, 1)"},
                        {"config", config},
                        {"results", rows}};
  const std::string dir = options.out_dir;
  write_file_atomic(dir + "/results.json", doc.dump(2) + "\n");
  write_file_atomic(dir + "/results.csv", benchmark_csv(result.rows));
  std::string md = "# Codec benchmark\n\n";
  md += fmt::format(
      "Window {:g} s; stride N/2 over the held-out episodes. NMSE: squared error in the "
      "training set's quantile-normalized units (q01/q99 → [−1, 1], not clipped) against the "
      "recorded actions, as `trajcat eval-recon` reports it (results.csv/json also have "
      "nmse_clipped, against the clipped normalized actions), mean over real steps and "
      "dimensions; "
      "MAE and max abs in the data's units, against the actions; size in numbers (continuous) "
      "or tokens (tok) per chunk and per second of motion; encode/decode: median wall-clock ms "
      "per chunk at batch 1.\n\n",
      options.window_s);
  md += benchmark_markdown(result.rows);
  write_file_atomic(dir + "/results.md", md);
  if (options.plot) {
    try {
      write_plot(result.rows, dir + "/rd.png", several);
      log.line("wrote " + dir + "/rd.png");
    } catch (const Error& e) {
      result.plot_error = e.what();
      log.line(fmt::format("rd.png not written: {}", e.what()));
    }
  }
  log.line(fmt::format("bench-codecs done: {} row(s) → {}/results.md", result.rows.size(), dir));
  return result;
}

}  // namespace trajcat::eval
