// The codec benchmark's outputs: results.json/csv/md and rd.png (eval/codec_benchmark.h).
#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <fmt/format.h>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/eval/codec_benchmark.h"
#include "trajcat/eval/line_plot.h"

namespace trajcat::eval {
namespace {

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
    const std::string series = r.knob.find("(file") != std::string::npos ? r.knob : r.codec;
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

nlohmann::json benchmark_config(const std::vector<BenchmarkDataset>& datasets,
                                const BenchmarkOptions& options) {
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
  return config;
}

nlohmann::json benchmark_json(const std::vector<BenchmarkDataset>& datasets,
                              const BenchmarkOptions& options,
                              const std::vector<BenchmarkRow>& rows) {
  nlohmann::json results = nlohmann::json::array();
  for (const BenchmarkRow& r : rows) results.push_back(r.to_json());
  return {{"format", "trajcat.codec-benchmark"},
          {"version", 1},
          {"nmse",
           "mean over real test steps and dimensions of (n(decoded) - n(actual))^2 "
           "with n(x) = 2 (x - q01) / (q99 - q01) - 1, quantiles per dimension "
           "over the training set at all rates, no clip (against the recorded "
           "actions, eval-recon's definition); nmse_clipped: against "
           "clip(n(actual), -1, 1)"},
          {"config", benchmark_config(datasets, options)},
          {"results", results}};
}

std::string results_markdown(const BenchmarkOptions& options,
                             const std::vector<BenchmarkRow>& rows) {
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
  return md + benchmark_markdown(rows);
}

}  // namespace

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

std::string write_benchmark_report(const std::vector<BenchmarkDataset>& datasets,
                                   const BenchmarkOptions& options,
                                   const std::vector<BenchmarkRow>& rows) {
  const std::string& dir = options.out_dir;
  write_file_atomic(dir + "/results.json", benchmark_json(datasets, options, rows).dump(2) + "\n");
  write_file_atomic(dir + "/results.csv", benchmark_csv(rows));
  write_file_atomic(dir + "/results.md", results_markdown(options, rows));
  if (!options.plot) return "";
  try {
    write_plot(rows, dir + "/rd.png", datasets.size() > 1);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace trajcat::eval
