// Update throughput per algorithm at the paper's shapes (batch 256, 2×256 ReLU):
// obs 60 / act 2 (PointGoal1) and obs 17 / act 6 (HalfCheetah), 1 and 2 threads.
// Counters: updates/s and the achieved GEMM GFLOP/s (FLOPs counted by the networks).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <Eigen/Core>

#include "rl/algo/registry.hpp"
#include "sim/core/rng.hpp"

namespace {

void BM_Update(benchmark::State& state, const std::string& algo, int obs, int act) {
  const int threads = int(state.range(0));
  Eigen::setNbThreads(1);
  omp_set_num_threads(threads);
  fdpi::rl::Settings s = fdpi::rl::algo_settings(algo);
  s.set("threads=" + std::to_string(threads), algo);
  auto a = fdpi::rl::make_algorithm(algo, obs, act, s, 1);
  fdpi::rl::ReplayBuffer buf(4096, obs, act, 3);
  fdpi::sim::Rng r(4);
  std::vector<float> x(obs), u(act), x2(obs);
  for (int k = 0; k < 4096; ++k) {
    for (auto& v : x) v = float(r.uniform(-1, 1));
    for (auto& v : x2) v = float(r.uniform(-1, 1));
    for (auto& v : u) v = float(r.uniform(-1, 1));
    buf.add(x.data(), u.data(), x2.data(), float(r.uniform()), r.uniform() < 0.3, false, 0.f, 0.f, k % 2);
  }
  fdpi::rl::Batch<float> b;
  fdpi::rl::Metrics m;
  buf.sample(256, b);
  a->update(b, m);  // sizes the workspaces
  fdpi::rl::nn::g_gemm_flops = 0;
  for (auto _ : state) {
    buf.sample(256, b);
    a->update(b, m);
  }
  state.counters["updates/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(fdpi::rl::nn::g_gemm_flops * 1e-9, benchmark::Counter::kIsRate);
  state.counters["GFLOP/update"] = fdpi::rl::nn::g_gemm_flops * 1e-9 / double(state.iterations());
}

const bool registered = [] {
  for (const auto& info : fdpi::rl::algorithms())
    for (auto [obs, act] : {std::pair{60, 2}, std::pair{17, 6}})
      benchmark::RegisterBenchmark(("Update/" + info.id + "/obs" + std::to_string(obs) + "_act" + std::to_string(act)).c_str(),
                                   BM_Update, info.id, obs, act)
          ->ArgName("threads")
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
