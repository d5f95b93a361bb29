// trajcat bench-codecs: every codec of the registry, swept over its size knob, on the same data
// (eval/codec_benchmark.h): code size against reconstruction error and speed.

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "load_flags.h"
#include "trajcat/codec/action_codec.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/episode_split.h"
#include "trajcat/eval/codec_benchmark.h"

namespace trajcat::cli {
namespace {

const char* const kDefaultCodecs = "raw,dct,bspline,fast,vq,cat";

struct BenchCodecsArgs {
  std::vector<std::string> data, test_data;
  std::string rates, out, train_episodes, test_episodes, codecs, name;
  std::vector<std::string> sweeps;
  std::vector<std::string> codec_files;
  int64_t refine_steps = 0;  ///< also the CAT files with latent refinement
  double refine_lr = 0.05;
  double input_fs = 0.0;
  double window = 1.0;
  std::string action_key, action_kinds;
  int64_t steps = 0, batch = 0, max_fit_chunks = 0, max_test_windows = 0;
  uint64_t seed = 0;
  int threads = 0, timing_repeats = 21;
  bool no_plot = false, quiet = false;
};

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    size_t comma = text.find(',', start);
    std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// "lerobot-g1-pick-bottle", "demo" ← ".../demo.hdf5"; the parent directory's name is used
/// instead when several paths share a stem (robosuite-demos/lift/demo.hdf5 → "lift").
std::vector<std::string> path_labels(const std::vector<std::string>& paths) {
  auto stem = [](const std::string& p) {
    std::filesystem::path path(p);
    while (!path.empty() && path.filename().empty()) path = path.parent_path();  // trailing /
    return path.stem().string();
  };
  std::vector<std::string> labels;
  for (const std::string& p : paths) labels.push_back(stem(p));
  for (size_t i = 0; i < paths.size(); ++i) {
    if (std::count(labels.begin(), labels.end(), labels[i]) > 1) {
      std::filesystem::path parent = std::filesystem::path(paths[i]).parent_path();
      if (!parent.filename().empty()) labels[i] = parent.filename().string();
    }
  }
  return labels;
}

data::Dataset load(const BenchCodecsArgs& a, const std::string& path) {
  data::LoadOptions o;
  o.fs = a.input_fs;
  o.rate_flag = "--input-fs";
  o.action_key = a.action_key;
  o.load_observations = false;
  data::Dataset ds = data::load_dataset(path, o);
  if (!a.action_kinds.empty()) {
    auto kinds = parse_action_kinds(a.action_kinds, ds.action_dim());
    for (auto& e : ds.episodes) e.action_kinds = kinds;
  }
  return ds;
}

/// One benchmark per --data file, its episodes split by --train-episodes/--test-episodes.
std::vector<eval::BenchmarkDataset> held_out_within(const BenchCodecsArgs& a) {
  TRAJCAT_CHECK(!a.train_episodes.empty() || !a.test_episodes.empty(),
                "bench-codecs: give --test-episodes (and optionally --train-episodes) to hold "
                "out episodes of --data, or --test-data for separate test files");
  TRAJCAT_CHECK(a.name.empty() || a.data.size() == 1,
                "bench-codecs: --name needs a single --data (or --test-data)");
  std::optional<data::EpisodeSelection> train, test;
  if (!a.train_episodes.empty()) train = data::EpisodeSelection::parse(a.train_episodes);
  if (!a.test_episodes.empty()) test = data::EpisodeSelection::parse(a.test_episodes);
  const std::vector<std::string> labels = path_labels(a.data);
  std::vector<eval::BenchmarkDataset> out;
  for (size_t i = 0; i < a.data.size(); ++i) {
    data::EpisodeSplit split =
        data::split_episodes(load(a, a.data[i]), train, test, "bench-codecs: " + a.data[i]);
    if (split.overlap > 0) {
      fmt::print(stderr,
                 "bench-codecs: warning: {}: {} episode(s) are in both the training and the "
                 "test selection\n",
                 a.data[i], split.overlap);
    }
    out.push_back(
        {a.name.empty() ? labels[i] : a.name, std::move(split.train), std::move(split.test)});
  }
  return out;
}

/// One benchmark trained on every --data file and tested on every --test-data file.
eval::BenchmarkDataset separate_test_files(const BenchCodecsArgs& a) {
  const data::EpisodeSelection train_sel = data::EpisodeSelection::parse(a.train_episodes);
  const data::EpisodeSelection test_sel = data::EpisodeSelection::parse(a.test_episodes);
  eval::BenchmarkDataset ds;
  for (const std::string& path : a.data) {
    data::append_episodes(ds.train, data::select_episodes(load(a, path), [&](int64_t k) {
                            return train_sel.contains(k);
                          }));
  }
  for (const std::string& path : a.test_data) {
    data::append_episodes(ds.test, data::select_episodes(load(a, path), [&](int64_t k) {
                            return test_sel.contains(k);
                          }));
  }
  TRAJCAT_CHECK(!ds.train.episodes.empty(), "bench-codecs: no training episode selected in --data");
  TRAJCAT_CHECK(!ds.test.episodes.empty(), "bench-codecs: no test episode selected in --test-data");
  const std::vector<std::string> labels = path_labels(a.data);
  ds.name = !a.name.empty()      ? a.name
            : labels.size() == 1 ? labels[0]
                                 : fmt::format("{}+{}", labels[0], labels.size() - 1);
  return ds;
}

std::vector<eval::BenchmarkDataset> load_datasets(const BenchCodecsArgs& a) {
  if (a.test_data.empty()) return held_out_within(a);
  std::vector<eval::BenchmarkDataset> out;
  out.push_back(separate_test_files(a));
  return out;
}

std::vector<eval::CodecVariant> variants(const BenchCodecsArgs& a) {
  const bool explicit_codecs = !a.codecs.empty();
  std::vector<std::string> codecs = split_commas(explicit_codecs ? a.codecs : kDefaultCodecs);
  std::vector<std::string> registered = codec::codec_names();
  if (!explicit_codecs) {
    std::vector<std::string> missing;
    codecs.erase(std::remove_if(codecs.begin(), codecs.end(),
                                [&](const std::string& c) {
                                  bool absent = std::find(registered.begin(), registered.end(),
                                                          c) == registered.end();
                                  if (absent) missing.push_back(c);
                                  return absent;
                                }),
                 codecs.end());
    if (!missing.empty()) {
      fmt::print(stderr, "bench-codecs: not built into this trajcat, skipped: {}\n",
                 fmt::join(missing, ", "));
    }
  }
  std::map<std::string, std::vector<eval::CodecVariant>> sweeps;
  for (const std::string& s : a.sweeps) {
    std::vector<eval::CodecVariant> v = eval::parse_sweep(s);
    auto& list = sweeps[v.front().name];
    list.insert(list.end(), v.begin(), v.end());
    if (std::find(codecs.begin(), codecs.end(), v.front().name) == codecs.end()) {
      codecs.push_back(v.front().name);
    }
  }
  std::vector<eval::CodecVariant> out;
  for (const std::string& c : codecs) {
    TRAJCAT_CHECK(std::find(registered.begin(), registered.end(), c) != registered.end(),
                  "bench-codecs: unknown codec '{}' (built in: {})", c,
                  fmt::join(registered, ", "));
    auto it = sweeps.find(c);
    std::vector<eval::CodecVariant> v = it != sweeps.end() ? it->second : eval::default_sweep(c);
    out.insert(out.end(), v.begin(), v.end());
  }
  for (const std::string& f : a.codec_files) {
    eval::CodecVariant v;
    v.file = f;
    out.push_back(v);
  }
  // The CAT files again with latent refinement, as rows of their own (other codecs have none).
  for (const std::string& f : a.codec_files) {
    if (a.refine_steps == 0) break;
    if (codec::load_codec(f)->name() != "cat") continue;
    eval::CodecVariant v;
    v.file = f;
    v.options = {{"refine_steps", a.refine_steps}, {"refine_lr", a.refine_lr}};
    out.push_back(v);
  }
  TRAJCAT_CHECK(!out.empty(), "bench-codecs: no codec to run (registered: {})",
                fmt::join(registered, ", "));
  return out;
}

void add_bench_codecs_options(CLI::App& cmd, BenchCodecsArgs& a) {
  cmd.add_option("--data", a.data,
                 "datasets (LeRobot, zarr, HDF5, CSV); each is benchmarked "
                 "on its own unless --test-data is given")
      ->required();
  cmd.add_option("--fs", a.rates, "rates (Hz): training union and evaluation, e.g. 10,15,30,60")
      ->required()
      ->check(rate_list());
  cmd.add_option("--out", a.out, "output directory (results.md/csv/json, rd.png, codecs/)")
      ->required();
  cmd.add_option("--train-episodes", a.train_episodes,
                 "training episodes of each --data, e.g. 0-89 (default: all not in "
                 "--test-episodes; all with --test-data)")
      ->check(episode_list());
  cmd.add_option("--test-episodes", a.test_episodes,
                 "held-out episodes of each --data, e.g. 90-99 (default: all not in "
                 "--train-episodes); with --test-data, selects inside the test files")
      ->check(episode_list());
  cmd.add_option("--test-data", a.test_data,
                 "separate test datasets: one benchmark trained on every --data and tested on "
                 "these");
  cmd.add_option("--name", a.name, "dataset name in tables (default: from the path)");
  cmd.add_option(
      "--codecs", a.codecs,
      fmt::format("codecs to run, comma-separated (default: {}, those built in)", kDefaultCodecs));
  cmd.add_option("--codec-file", a.codec_files,
                 "also measure an already fitted codec file (e.g. a CAT tokenizer trained with a "
                 "larger budget); it is not refitted (repeatable)");
  cmd.add_option("--refine-steps", a.refine_steps,
                 "also measure every CAT --codec-file with this many steps of latent refinement "
                 "at encode (rows 'cat K=4 refine=N'; default 0: not measured)")
      ->check(CLI::NonNegativeNumber);
  cmd.add_option("--refine-lr", a.refine_lr, "step size of latent refinement (default 0.05)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--sweep", a.sweeps,
                 "variants of one codec instead of its default sweep: "
                 "name:knob=v1,v2,...[:key=value]..., e.g. bspline:control_points=4,8,16 or "
                 "cat:num_latents=2,4:preset=tiny (repeatable)");
  cmd.add_option("--window", a.window, "chunk window in seconds (N = round(fs · window))")
      ->capture_default_str()
      ->check(seconds(kMinWindowS, kMaxWindowS));
  cmd.add_option("--steps", a.steps, "optimizer steps for learned codecs (0 = codec default)")
      ->capture_default_str();
  cmd.add_option("--batch", a.batch, "batch size for learned codecs (0 = codec default)")
      ->capture_default_str();
  cmd.add_option("--seed", a.seed, "random seed of every fit")->capture_default_str();
  cmd.add_option("--threads", a.threads, "CPU threads (0 or default: all cores)")->check(threads());
  cmd.add_option("--max-fit-chunks", a.max_fit_chunks,
                 "cap on the windows closed-form fits enumerate (0 = all)")
      ->capture_default_str();
  cmd.add_option("--max-test-windows", a.max_test_windows,
                 "evaluate at most this many test windows per rate, evenly spaced (0 = all)")
      ->capture_default_str();
  cmd.add_option("--timing-repeats", a.timing_repeats, "timing samples per codec and rate")
      ->capture_default_str();
  cmd.add_option("--input-fs", a.input_fs,
                 "control rate of sources that record none (old robosuite HDF5, zarr, CSV "
                 "without a time column)")
      ->check(rate_hz());
  cmd.add_option("--action-key", a.action_key, "name of the action column/dataset");
  cmd.add_option("--action-kinds", a.action_kinds,
                 "per-dimension semantics, e.g. 'delta*6,gripper' (decides resampling)");
  cmd.add_flag("--no-plot", a.no_plot, "do not draw rd.png");
  cmd.add_flag("--quiet", a.quiet, "no progress output");
}

eval::BenchmarkOptions benchmark_options(const BenchCodecsArgs& a) {
  eval::BenchmarkOptions o;
  o.rates = parse_number_list(a.rates, "--fs");
  o.codecs = variants(a);
  o.window_s = a.window;
  o.fit.steps = a.steps;
  o.fit.batch = a.batch;
  o.fit.seed = a.seed;
  o.fit.threads = a.threads;
  o.fit.max_chunks = a.max_fit_chunks;
  o.max_test_windows = a.max_test_windows;
  o.timing_repeats = a.timing_repeats;
  o.out_dir = a.out;
  o.plot = !a.no_plot;
  o.quiet = a.quiet;
  return o;
}

void run_bench_codecs(const BenchCodecsArgs& a) {
  std::vector<std::string> inputs = a.data;
  inputs.insert(inputs.end(), a.test_data.begin(), a.test_data.end());
  inputs.insert(inputs.end(), a.codec_files.begin(), a.codec_files.end());
  check_output_directory("--out", a.out, inputs);
  eval::BenchmarkOptions o = benchmark_options(a);
  TRAJCAT_CHECK(a.steps >= 0 && a.batch >= 0 && a.max_fit_chunks >= 0 && a.max_test_windows >= 0 &&
                    a.timing_repeats >= 1,
                "bench-codecs: --steps, --batch, --max-fit-chunks and --max-test-windows must "
                "be ≥ 0 and --timing-repeats ≥ 1");
  at::set_num_threads(resolve_threads(a.threads));
  o.run_info = {{"command", "bench-codecs"},        {"data", a.data},
                {"test_data", a.test_data},         {"train_episodes", a.train_episodes},
                {"test_episodes", a.test_episodes}, {"threads", at::get_num_threads()}};
  std::vector<eval::BenchmarkDataset> datasets = load_datasets(a);
  eval::BenchmarkResult r = eval::run_codec_benchmark(datasets, o);
  fmt::print("{}", eval::benchmark_markdown(r.rows));
  if (!r.plot_error.empty()) {
    fmt::print(stderr, "bench-codecs: warning: rd.png not written: {}\n", r.plot_error);
  }
  size_t failed = static_cast<size_t>(std::count_if(
      r.rows.begin(), r.rows.end(), [](const eval::BenchmarkRow& x) { return !x.error.empty(); }));
  fmt::print("{} result(s){} → {}/results.md, results.csv, results.json{}\n", r.rows.size(),
             failed > 0 ? fmt::format(" ({} failed)", failed) : std::string(), a.out,
             r.plot_error.empty() && o.plot ? ", rd.png" : "");
}

}  // namespace

void add_bench_codecs_command(CLI::App& app) {
  auto a = std::make_shared<BenchCodecsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench-codecs", "Compare action codecs (size vs reconstruction error vs speed) on datasets");
  add_bench_codecs_options(*cmd, *a);
  cmd->callback([a] { run_bench_codecs(*a); });
}

}  // namespace trajcat::cli
