// Update throughput per algorithm at the paper's shapes (batch 256, 2×256 ReLU):
// obs 60 / act 2 (PointGoal1) and obs 17 / act 6 (HalfCheetah), 1 and 2 threads; FCSRL's
// update at its defaults; on-policy epochs (rollout + update) and FCSRL's training loop
// in env steps/s. With FDPI_BENCH_TRIAL=RUN_DIR also the update on that trial's state
// checkpoint (UpdateOnTrial, below).
// Counters: updates/s and the achieved GEMM GFLOP/s (FLOPs counted by the networks).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <Eigen/Core>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "rl/algo/registry.hpp"
#include "rl/nn/adam.hpp"
#include "rl/nn/gemm.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/on_policy.hpp"
#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "suite/run_folder.hpp"

namespace {

void BM_Update(benchmark::State& state, const std::string& algo, int obs, int act, const std::string& precision) {
  const int threads = int(state.range(0));
  Eigen::setNbThreads(1);
  omp_set_num_threads(threads);
  fdpi::rl::Settings s = fdpi::rl::algo_settings(algo);
  s.set("threads=" + std::to_string(threads), algo);
  s.set("precision=" + precision, algo);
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

// FCSRL at its defaults: batch 256 windows of 10, 2×256 LayerNorm/SiLU blocks, z 64; with
// 2 threads the encoder and the four critics (and the target critics) run side by side
void BM_FcsrlUpdate(benchmark::State& state, int obs, int act) {
  Eigen::setNbThreads(1);
  const int threads = int(state.range(0));
  omp_set_num_threads(threads);
  fdpi::rl::Settings s = fdpi::rl::algo_settings("fcsrl");
  s.set("threads=" + std::to_string(threads), "fcsrl");
  fdpi::rl::Fcsrl<float> a(obs, act, s, 1);
  fdpi::rl::EpisodeReplay buf(8192, obs, act, 1, 300, 3);
  fdpi::sim::Rng r(4);
  std::vector<float> x(obs), u(act), x2(obs);
  for (int k = 0; k < 8000; ++k) {
    for (auto& v : x) v = float(r.uniform(-1, 1));
    for (auto& v : x2) v = float(r.uniform(-1, 1));
    for (auto& v : u) v = float(r.uniform(-1, 1));
    buf.add(0, x.data(), u.data(), x2.data(), float(r.uniform()), r.uniform() < 0.3 ? 1.f : 0.f, false, k % 250 == 249);
    if (k % 250 == 249) buf.commit(0);
  }
  fdpi::rl::SeqBatch<float> b;
  fdpi::rl::Metrics m;
  for (int k = 0; k < 2; ++k) buf.sample(256, a.window(), b), a.update(b, m);  // sizes the workspaces
  fdpi::rl::nn::g_gemm_flops = 0;
  for (auto _ : state) {
    buf.sample(256, a.window(), b);
    a.update(b, m);
  }
  state.counters["updates/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(fdpi::rl::nn::g_gemm_flops * 1e-9, benchmark::Counter::kIsRate);
  state.counters["GFLOP/update"] = fdpi::rl::nn::g_gemm_flops * 1e-9 / double(state.iterations());
}

// One Adam step on a group the size of a PointGoal1 critic (62 → 256 → 256 → 1, 82,177
// parameters) where a share of the entries has had no gradient for 2,000 steps (dead ReLU
// units): their first moments have decayed below the smallest normal float by then, which
// is what a long trial's checkpoints hold. Arg: that share in percent.
void BM_AdamStep(benchmark::State& state) {
  const size_t n = 62 * 256 + 256 + 256 * 256 + 256 + 256 + 1;
  const size_t dead = n * size_t(state.range(0)) / 100;
  fdpi::rl::nn::Adam<float> opt(n);
  std::vector<float> p(n), g(n);
  fdpi::sim::Rng r(5);
  for (auto& v : p) v = float(r.uniform(-0.1, 0.1));
  for (auto& v : g) v = float(r.uniform(-1e-3, 1e-3));
  opt.step(p.data(), g.data());
  std::fill(g.begin(), g.begin() + long(dead), 0.f);
  for (int k = 0; k < 2000; ++k) opt.step(p.data(), g.data());
  for (auto _ : state) {
    opt.step(p.data(), g.data());
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["steps/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// The update on a real trial's state: FDPI_BENCH_TRIAL=RUN_DIR names a SAC-FPI / SAC-FDPI
// (or other off-policy) trial folder with a state checkpoint; its parameters, optimiser
// moments and replay are loaded and the timed updates draw batches from that replay, with the
// trial's settings (its thread count too: the algorithm is built with it). Random data, as in Update/ above,
// hides what a long run's state does to the arithmetic (e.g. subnormal optimiser moments).
fdpi::suite::LoadedRun* g_trial = nullptr;
void BM_UpdateOnTrial(benchmark::State& state) {
  omp_set_num_threads(int(state.range(0)));
  fdpi::rl::Batch<float> b;
  fdpi::rl::Metrics m;
  auto& buf = *static_cast<fdpi::rl::ReplayBuffer*>(g_trial->trainer->replay());
  const int batch = int(g_trial->info.settings["batch"]);
  buf.sample(batch, b);
  g_trial->algo->update(b, m);
  for (auto _ : state) {
    buf.sample(batch, b);
    g_trial->algo->update(b, m);
  }
  state.counters["updates/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// On-policy epoch throughput: one iteration = one fresh epoch on the env (its rollout and
// its update), env steps/s including both; the paper's 4000-step epochs and OmniSafe's 20,000
void BM_Epoch(benchmark::State& state, const std::string& algo, const std::string& env) {
  Eigen::setNbThreads(1);
  const long epoch = state.range(0);
  fdpi::rl::Settings s = fdpi::rl::algo_settings(algo);
  s.set("steps=" + std::to_string(epoch), algo);
  s.set("steps_per_epoch=" + std::to_string(epoch), algo);
  const auto& spec = fdpi::sim::find_env(env)->spec;
  uint64_t seed = 0;
  for (auto _ : state) {
    auto a = fdpi::rl::make_on_policy_algorithm(algo, spec.obs_dim, spec.act_dim, s, ++seed);
    fdpi::rl::OnPolicyTrainer t(env, *a, s, seed);
    t.run([](const fdpi::rl::EpochRow&) {});
  }
  state.counters["env_steps/s"] = benchmark::Counter(double(state.iterations()) * double(epoch), benchmark::Counter::kIsRate);
}

// FCSRL end to end (collection with action repeat, its gradient steps, the evaluation
// skipped): env steps/s after the warm-up; one iteration = 32,000 learning env steps
void BM_FcsrlTrain(benchmark::State& state, const std::string& env) {
  Eigen::setNbThreads(1);
  fdpi::rl::Settings s = fdpi::rl::algo_settings("fcsrl");
  fdpi::rl::declare_fcsrl_trainer_settings(s);
  s.set("threads=" + std::to_string(state.range(0)), "fcsrl");
  const auto& spec = fdpi::sim::find_env(env)->spec;
  const long warm = long(16 / 8) * spec.max_steps * 8, learn = 32000;  // 16 episodes on 8 envs
  s.set("steps=" + std::to_string(warm + learn), "fcsrl");
  s.set("eval_every=1e9", "fcsrl");
  s.set("eval_episodes=1", "fcsrl");
  double secs = 0;
  for (auto _ : state) {
    fdpi::rl::Fcsrl<float> a(spec.obs_dim, spec.act_dim, s, 1);
    fdpi::rl::FcsrlTrainer t(env, a, s, 1);
    double warm_end = 0, end = 0;
    const auto t0 = std::chrono::steady_clock::now();
    t.run([&](const fdpi::rl::EvalRow&) { end = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); },
          [&](long steps) {
            if (steps <= warm) warm_end = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          });
    secs += end - warm_end;
    state.SetIterationTime(end - warm_end);
  }
  state.counters["env_steps/s"] = double(state.iterations()) * double(learn) / secs;
}

const bool registered = [] {
  benchmark::RegisterBenchmark("Adam/critic_size", BM_AdamStep)
      ->ArgName("dead_pct")
      ->Arg(0)
      ->Arg(30)
      ->Arg(100)
      ->UseRealTime()
      ->Unit(benchmark::kMicrosecond);
  for (const char* algo : {"ppo-lag", "cpo"})
    benchmark::RegisterBenchmark((std::string("Epoch/") + algo + "/SafetyPointGoal1-v0").c_str(), BM_Epoch, algo,
                                 "SafetyPointGoal1-v0")
        ->ArgName("steps")
        ->Arg(4000)
        ->Arg(20000)
        ->UseRealTime()
        ->Unit(benchmark::kSecond);
  benchmark::RegisterBenchmark("Train/fcsrl/SafetyPointGoal1-v0", BM_FcsrlTrain, "SafetyPointGoal1-v0")
      ->ArgName("threads")
      ->Arg(1)
      ->Arg(2)
      ->UseManualTime()
      ->Iterations(1)
      ->Unit(benchmark::kSecond);
  for (auto [obs, act] : {std::pair{60, 2}, std::pair{17, 6}})
    benchmark::RegisterBenchmark(("Update/fcsrl/obs" + std::to_string(obs) + "_act" + std::to_string(act)).c_str(),
                                 BM_FcsrlUpdate, obs, act)
        ->ArgName("threads")
        ->Arg(1)
        ->Arg(2)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  for (const auto& info : fdpi::rl::algorithms()) {
    if (fdpi::rl::is_on_policy(info.id) || fdpi::rl::is_fcsrl(info.id)) continue;  // above
    for (auto [obs, act] : {std::pair{60, 2}, std::pair{17, 6}})
      for (const char* prec : {"fp32", "bf16"}) {
        if (std::string(prec) == "bf16" && !fdpi::rl::nn::gemm::bf16_supported()) continue;
        const std::string name = "Update/" + info.id + "/obs" + std::to_string(obs) + "_act" + std::to_string(act) +
                                 (std::string(prec) == "bf16" ? "/bf16" : "");
        benchmark::RegisterBenchmark(name.c_str(), BM_Update, info.id, obs, act, std::string(prec))
            ->ArgName("threads")
            ->Arg(1)
            ->Arg(2)
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
  }
  return true;
}();

// FDPI_BENCH_TRIAL's benchmark, registered from main: loading a trial needs the env and
// algorithm registries, which static initialisation (where the others register) may not
// have built yet
void register_trial() {
  if (const char* dir = std::getenv("FDPI_BENCH_TRIAL")) {
    static fdpi::suite::LoadedRun run;
    try {
      fdpi::suite::load_learner(run, dir, "bench_update (FDPI_BENCH_TRIAL)", true, true);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_update: FDPI_BENCH_TRIAL=%s: %s\n", dir, e.what());
      std::exit(2);
    }
    g_trial = &run;
    const std::string name = "UpdateOnTrial/" + run.info.algo + "/" + run.info.env + "/at:" + std::to_string(run.at_step);
    benchmark::RegisterBenchmark(name.c_str(), BM_UpdateOnTrial)
        ->ArgName("threads")
        ->Arg(int(run.info.settings["threads"]))
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_trial();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
