// Simulation throughput per task: raw physics steps/s (mj_step at a state mid-demonstration,
// with contacts) and environment steps/s (controller + observation + success check) while the
// scripted expert drives the robot, at 10 and 50 Hz; camera frames/s per resolution.
//
//   build/bench/trajcat_sim_bench --benchmark_counters_tabular=true

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "trajcat/sim/env.h"
#include "trajcat/sim/expert.h"
#include "trajcat/sim/renderer.h"

namespace {

using trajcat::sim::Env;
using trajcat::sim::EnvConfig;
using trajcat::sim::Observation;

const std::vector<std::string>& tasks() {
  static const std::vector<std::string> names = trajcat::sim::task_names();
  return names;
}

/// An expert-driven state `seconds` into seed 0's demonstration.
std::vector<float> state_after(Env& env, double seconds) {
  auto expert =
      trajcat::sim::make_expert(env.task().info().name, env.fs(), env.config().controller);
  Observation obs = env.reset(0);
  expert->reset(0);
  for (int k = 0; k < static_cast<int>(seconds * env.fs()); ++k) {
    auto r = env.step(expert->act(obs));
    obs = std::move(r.obs);
    if (r.done) break;
  }
  return env.state();
}

void BM_PhysicsStep(benchmark::State& state) {
  const std::string& task = tasks()[static_cast<size_t>(state.range(0))];
  Env env(task);
  const std::vector<float> snapshot = state_after(env, 3.0);
  env.set_state(snapshot);
  const mjModel* m = env.model();
  mjData* d = env.data();
  int64_t since_restore = 0;
  for (auto _ : state) {
    mj_step(m, d);
    if (++since_restore == 250) {  // keep the state representative (no gravity compensation)
      state.PauseTiming();
      env.set_state(snapshot);
      since_restore = 0;
      state.ResumeTiming();
    }
  }
  state.SetLabel(task);
  state.counters["physics_steps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["contacts"] = d->ncon;
}

void BM_EnvStep(benchmark::State& state) {
  const std::string& task = tasks()[static_cast<size_t>(state.range(0))];
  const double fs = static_cast<double>(state.range(1));
  EnvConfig config;
  config.fs = fs;
  Env env(task, config);
  auto expert = trajcat::sim::make_expert(task, fs, config.controller);
  uint64_t seed = 0;
  Observation obs = env.reset(seed);
  expert->reset(seed);
  for (auto _ : state) {
    auto r = env.step(expert->act(obs));
    obs = std::move(r.obs);
    if (r.done) {
      ++seed;
      obs = env.reset(seed);
      expert->reset(seed);
    }
  }
  state.SetLabel(task + " @ " + std::to_string(state.range(1)) + " Hz");
  const double steps = static_cast<double>(state.iterations());
  state.counters["env_steps/s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["physics_steps/s"] =
      benchmark::Counter(steps * env.controller().substeps(), benchmark::Counter::kIsRate);
  state.counters["realtime_x"] = benchmark::Counter(steps / fs, benchmark::Counter::kIsRate);
}

/// Camera frames/s (OSMesa software rendering, one thread) of one camera at a square
/// resolution on a lift state mid-demonstration, at three render qualities: 0 the scene's own
/// (4096² shadow map, 4× multisampling: videos), 1 RenderQuality::observation() (what
/// Env::camera_images() uses), 2 no shadows and no multisampling. frames/s counts images: two
/// cameras per step halve the steps/s a collection or a pixel policy gets.
void BM_CameraFrame(benchmark::State& state) {
  const std::string camera = state.range(0) == 0 ? "agentview" : "eye_in_hand";
  const int size = static_cast<int>(state.range(1));
  const trajcat::sim::RenderQuality qualities[] = {
      {}, trajcat::sim::RenderQuality::observation(), {0, 0, false}};
  const char* names[] = {"scene", "observation", "no shadows"};
  Env env("lift");
  env.set_state(state_after(env, 2.0));
  trajcat::sim::OffscreenRenderer renderer(env.model(), size, size, qualities[state.range(2)]);
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(env.data(), camera));
  state.SetLabel(camera + " " + std::to_string(size) + "px, " + names[state.range(2)]);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void camera_args(benchmark::internal::Benchmark* b) {
  for (int quality : {0, 1, 2}) {
    for (int camera : {0, 1}) {
      for (int size : {64, 84, 96, 128, 256}) b->Args({camera, size, quality});
    }
  }
}

void task_args(benchmark::internal::Benchmark* b) {
  for (int i = 0; i < static_cast<int>(tasks().size()); ++i) b->Arg(i);
}

void task_rate_args(benchmark::internal::Benchmark* b) {
  for (int i = 0; i < static_cast<int>(tasks().size()); ++i) {
    for (int fs : {10, 50}) b->Args({i, fs});
  }
}

BENCHMARK(BM_PhysicsStep)->Apply(task_args)->MinTime(1.0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EnvStep)->Apply(task_rate_args)->MinTime(2.0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CameraFrame)
    ->Apply(camera_args)
    ->MinTime(1.0)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
