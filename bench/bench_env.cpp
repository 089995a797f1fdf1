// Env-step throughput (Google Benchmark): every registered task on one core with the
// observation built, and VecEnv at 1 and 2 threads (and SafetyPointGoal1-v0 at the sizes the
// Python benchmark, bench/bench_python.py, steps beside it). Actions are uniform random,
// drawn ahead of time so the timing is the simulator's alone.
#include <benchmark/benchmark.h>

#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/core/vec_env.hpp"

namespace {

std::vector<float> random_actions(int n, int act_dim, uint64_t seed) {
  fdpi::sim::Rng rng(seed);
  std::vector<float> a(size_t(n) * act_dim);
  for (float& x : a) x = float(rng.uniform(-1.0, 1.0));
  return a;
}

void BM_EnvStep(benchmark::State& state, const std::string& id) {
  auto env = fdpi::sim::make_env(id);
  const auto& spec = env->spec();
  env->seed(1);
  std::vector<float> obs(spec.obs_dim);
  env->reset(obs.data());
  constexpr int kActions = 4096;
  const auto actions = random_actions(kActions, spec.act_dim, 7);
  int k = 0;
  for (auto _ : state) {
    const auto r = env->step(&actions[size_t(k) * spec.act_dim], obs.data());
    if (r.terminated || r.truncated) env->reset(obs.data());
    k = (k + 1) % kActions;
    benchmark::DoNotOptimize(obs.data());
  }
  state.counters["env_steps/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_VecEnv(benchmark::State& state, const std::string& id) {
  const int n = int(state.range(0)), threads = int(state.range(1));
  fdpi::sim::VecEnv venv(id, n, 1, threads);
  venv.reset();
  constexpr int kBatches = 256;
  const auto actions = random_actions(kBatches * n, venv.spec().act_dim, 7);
  int k = 0;
  for (auto _ : state) {
    venv.step(&actions[size_t(k) * n * venv.spec().act_dim]);
    k = (k + 1) % kBatches;
    benchmark::DoNotOptimize(venv.obs());
  }
  state.counters["env_steps/s"] =
      benchmark::Counter(double(state.iterations()) * n, benchmark::Counter::kIsRate);
}

const bool registered = [] {
  for (const auto& e : fdpi::sim::registry())
    benchmark::RegisterBenchmark(("EnvStep/" + e.spec.id).c_str(), BM_EnvStep, e.spec.id)->UseRealTime();
  for (const char* id : {"SafetyPointGoal1-v0", "SafetyCarGoal1-v0", "SafetyHalfCheetahVelocity-v1",
                         "SafetyHopperVelocity-v1", "SafetySwimmerVelocity-v1", "SafetyWalker2dVelocity-v1",
                         "SafetyAntVelocity-v1", "SafetyHumanoidVelocity-v1"})
    benchmark::RegisterBenchmark((std::string("VecEnv/") + id).c_str(), BM_VecEnv, std::string(id))
        ->ArgNames({"envs", "threads"})
        ->Args({8, 1})
        ->Args({8, 2})
        ->Args({32, 1})
        ->Args({32, 2})
        ->UseRealTime();
  // the sizes bench/bench_python.py steps from Python, beside these
  benchmark::RegisterBenchmark("VecEnv/SafetyPointGoal1-v0", BM_VecEnv, std::string("SafetyPointGoal1-v0"))
      ->ArgNames({"envs", "threads"})
      ->Args({1, 1})
      ->Args({16, 1})
      ->Args({64, 1})
      ->UseRealTime();
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
