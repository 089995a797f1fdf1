// Durable-trial costs at the paper's scale: SAC-FDPI at PointGoal1's sizes (obs 60, act 2,
// 2×256 networks) with a 2e6-entry replay.
//   Checkpoint/full     the first checkpoint of a full buffer (every record appended)
//   Checkpoint/interval the checkpoint of one evaluation interval (20,000 new records)
//   Resume              load + restore of the 2e6 records and the learner state
// Counters: checkpoint.bin and replay-log bytes. The overhead on training is the interval
// checkpoint's time over the training time of 20,000 samples (10,000 updates).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "rl/algo/registry.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/rng.hpp"

namespace {
namespace fs = std::filesystem;
constexpr int kObs = 60, kAct = 2;
constexpr size_t kCap = 2000000;

struct Fixture {
  fdpi::rl::Settings s = fdpi::rl::trial_settings("sac-fdpi");
  std::unique_ptr<fdpi::rl::OffPolicyAlgorithm<float>> algo = fdpi::rl::make_algorithm("sac-fdpi", kObs, kAct, s, 1);
  fdpi::rl::ReplayBuffer buf{kCap, kObs, kAct, 3};
  fdpi::sim::Rng r{4};
  std::vector<float> x = std::vector<float>(kObs), u = std::vector<float>(kAct), x2 = std::vector<float>(kObs);
  void add(size_t n) {
    for (size_t k = 0; k < n; ++k) {
      for (auto& v : x) v = float(r.uniform(-1, 1));
      for (auto& v : x2) v = float(r.uniform(-1, 1));
      for (auto& v : u) v = float(r.uniform(-1, 1));
      buf.add(x.data(), u.data(), x2.data(), float(r.uniform()), r.uniform() < 0.05, false, 0.f, 0.f, false);
    }
  }
  void fill(fdpi::sim::StateIO& w) {
    algo->persist(w);
    buf.persist(w);
  }
};

fs::path dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string("fdpi_bench_ckpt_") + name);
  fs::remove_all(d);
  return d;
}

void BM_CheckpointFull(benchmark::State& state) {
  Fixture f;
  f.add(kCap);
  const fs::path d = dir("full");
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(d);
    fdpi::rl::TrialStore store(d);
    state.ResumeTiming();
    store.save(&f.buf, [&](fdpi::sim::StateIO& w) { f.fill(w); });
    state.counters["ckpt_MB"] = double(store.stats().ckpt_bytes) / 1e6;
    state.counters["log_MB"] = double(store.stats().log_bytes) / 1e6;
  }
  fs::remove_all(d);
}

void BM_CheckpointInterval(benchmark::State& state) {
  Fixture f;
  f.add(kCap - 20000 * 8);
  const fs::path d = dir("interval");
  fdpi::rl::TrialStore store(d);
  store.save(&f.buf, [&](fdpi::sim::StateIO& w) { f.fill(w); });
  for (auto _ : state) {
    state.PauseTiming();
    f.add(20000);
    state.ResumeTiming();
    store.save(&f.buf, [&](fdpi::sim::StateIO& w) { f.fill(w); });
    state.counters["appended"] = double(store.stats().appended);
    state.counters["ckpt_MB"] = double(store.stats().ckpt_bytes) / 1e6;
  }
  fs::remove_all(d);
}

void BM_Resume(benchmark::State& state) {
  const fs::path d = dir("resume");
  {
    Fixture f;
    f.add(kCap);
    fdpi::rl::TrialStore store(d);
    store.save(&f.buf, [&](fdpi::sim::StateIO& w) { f.fill(w); });
  }
  Fixture g;
  for (auto _ : state) {
    fdpi::rl::TrialStore store(d);
    std::string note;
    auto p = store.load(note);
    fdpi::sim::StateIO r(*p);
    store.read_position(r);
    g.fill(r);
    store.restore_ring(g.buf);
    benchmark::DoNotOptimize(g.buf.size());
  }
  fs::remove_all(d);
}

}  // namespace

BENCHMARK(BM_CheckpointFull)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();
BENCHMARK(BM_CheckpointInterval)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
BENCHMARK(BM_Resume)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK_MAIN();
