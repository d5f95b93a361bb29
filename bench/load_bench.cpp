// Load throughput (frames/s) of each reader on the real data beside the project:
//   build/bench/trajcat_load_bench            (bench/run_load_bench.sh prints the table)
// Each iteration loads the whole set from disk (page cache warm after the first) through
// load_dataset, i.e. format detection, decoding, and validation, with malloc tuned as the
// trajcat programs tune it (core/malloc_tuning.h). Rates are per wall-clock second (the LeRobot
// reader decodes on worker threads, so the calling thread's CPU time says little).

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "trajcat/core/malloc_tuning.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace {

namespace fs = std::filesystem;
using trajcat::data::Dataset;
using trajcat::data::LoadOptions;

std::string shared(const std::string& rel) {
  return (fs::path(TRAJCAT_SOURCE_DIR).parent_path() / "shared" / "data" / rel).string();
}

using Loader = Dataset (*)(const std::string&, const LoadOptions&);

Dataset load_default(const std::string& path, const LoadOptions& options) {
  return trajcat::data::load_dataset(path, options);
}

/// load_dataset minus the isolation of HDF5 reads (the reader run in this process), to
/// measure what reading in a child process costs (docs/reliability.md).
Dataset load_hdf5_in_process(const std::string& path, const LoadOptions& options) {
  Dataset ds = trajcat::data::read_hdf5_in_process(path, options);
  ds.validate(options.require_rate, options.check_finite);
  return ds;
}

void load_loop(benchmark::State& state, const std::vector<std::string>& paths, double fs_hz,
               Loader loader = load_default, int threads = 0) {
  for (const auto& p : paths) {
    if (!fs::exists(p)) {
      state.SkipWithError(("missing " + p).c_str());
      return;
    }
  }
  LoadOptions options;
  options.fs = fs_hz;
  options.threads = threads;
  int64_t frames = 0;
  int64_t bytes = 0;
  for (const auto& p : paths) {
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) bytes += static_cast<int64_t>(e.file_size());
      }
    } else {
      bytes += static_cast<int64_t>(fs::file_size(p));
    }
  }
  for (auto _ : state) {
    for (const auto& p : paths) {
      Dataset ds = loader(p, options);
      frames += ds.num_frames();
      benchmark::DoNotOptimize(ds.episodes.data());
    }
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(bytes * state.iterations());
}

void BM_LeRobotG1(benchmark::State& state) {
  load_loop(state, {shared("lerobot-g1-pick-bottle")}, 0.0);
}

/// The same on one thread (LoadOptions::threads = 1): what decoding files side by side buys.
void BM_LeRobotG1OneThread(benchmark::State& state) {
  load_loop(state, {shared("lerobot-g1-pick-bottle")}, 0.0, load_default, 1);
}

void BM_ZarrPushT(benchmark::State& state) {
  load_loop(state, {shared("pusht-zarr/pusht_cchi_v7_replay.zarr")}, 10.0);
}

std::vector<std::string> robosuite_paths() {
  std::vector<std::string> paths;
  for (const char* t : {"lift", "stack", "nut-assembly", "pick-place", "door", "wipe"}) {
    paths.push_back(shared(std::string("robosuite-demos/") + t + "/demo.hdf5"));
  }
  return paths;
}

void BM_Hdf5RobosuiteAll(benchmark::State& state) { load_loop(state, robosuite_paths(), 20.0); }

void BM_Hdf5RobosuiteAllInProcess(benchmark::State& state) {
  load_loop(state, robosuite_paths(), 20.0, load_hdf5_in_process);
}

// The G1 set converted to robomimic HDF5 (100 demos): the reader on a many-episode file.
const std::string& converted_g1() {
  static std::string converted = [] {
    std::string out = (fs::temp_directory_path() / "trajcat-bench-g1.hdf5").string();
    if (fs::exists(shared("lerobot-g1-pick-bottle"))) {
      trajcat::data::save_dataset(trajcat::data::load_dataset(shared("lerobot-g1-pick-bottle")),
                                  out);
    }
    return out;
  }();
  return converted;
}

void BM_Hdf5RobomimicG1(benchmark::State& state) { load_loop(state, {converted_g1()}, 0.0); }

void BM_Hdf5RobomimicG1InProcess(benchmark::State& state) {
  load_loop(state, {converted_g1()}, 0.0, load_hdf5_in_process);
}

/// save_dataset of the G1 set (100 demos, 8 MB of robomimic HDF5): the writer's share of
/// `trajcat convert`, atomic commit and fsync included.
void BM_SaveG1Hdf5(benchmark::State& state) {
  if (!fs::exists(shared("lerobot-g1-pick-bottle"))) {
    state.SkipWithError("missing the G1 set");
    return;
  }
  const Dataset ds = trajcat::data::load_dataset(shared("lerobot-g1-pick-bottle"));
  const std::string out = (fs::temp_directory_path() / "trajcat-bench-save-g1.hdf5").string();
  for (auto _ : state) trajcat::data::save_dataset(ds, out);
  std::error_code ec;
  state.SetBytesProcessed(static_cast<int64_t>(fs::file_size(out, ec)) * state.iterations());
  state.counters["frames/s"] = benchmark::Counter(
      static_cast<double>(ds.num_frames() * state.iterations()), benchmark::Counter::kIsRate);
  fs::remove(out, ec);
}

BENCHMARK(BM_LeRobotG1)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_LeRobotG1OneThread)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_SaveG1Hdf5)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Hdf5RobomimicG1)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Hdf5RobomimicG1InProcess)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Hdf5RobosuiteAll)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_Hdf5RobosuiteAllInProcess)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();
BENCHMARK(BM_ZarrPushT)->Unit(benchmark::kMillisecond)->MinTime(2.0)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();  // as the trajcat programs do
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
