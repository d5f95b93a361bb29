// Simulation throughput per task: raw physics steps/s (mj_step at a state mid-demonstration,
// with contacts) and environment steps/s (controller + observation + success check) while the
// scripted expert drives the robot, at 10 and 50 Hz.
//
//   build/bench/trajcat_sim_bench --benchmark_counters_tabular=true

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "trajcat/sim/env.h"
#include "trajcat/sim/expert.h"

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

}  // namespace

BENCHMARK_MAIN();
