// Trainer: the IS-weight recursion, the dual activation rule, determinism across thread
// counts, and an end-to-end smoke run of every algorithm.
#include <doctest/doctest.h>

#include <cmath>

#include "rl/algo/registry.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/registry.hpp"

using namespace fdpi::rl;

TEST_CASE("IS log-weights: stored before the step's ratio, β-decayed, clipped to [log 0.1, log 10]") {
  LogWeight w;  // β = 0.5
  const double ratios[5] = {0.2, -0.1, 3.0, -5.0, 0.4};
  // hand-computed: stored 0, 0.1, 0, 1.1512925, −0.5756463
  const double expect[5] = {0.0, 0.1, 0.0, 0.5 * std::log(10.0), 0.5 * (0.5 * std::log(10.0) - std::log(10.0))};
  for (int t = 0; t < 5; ++t) {
    CHECK(w.stored() == doctest::Approx(expect[t]).epsilon(1e-6));
    w.advance(ratios[t]);
  }
  w.reset();
  CHECK(w.stored() == 0.f);
}

TEST_CASE("dual activation: the mean of the last `window` feasible ratios must exceed d") {
  DualSwitch d(3, 0.95);
  CHECK_FALSE(d.active());  // empty window
  d.push(1.0);
  CHECK(d.active());
  d.push(1.0);
  d.push(0.9);  // mean 0.9667
  CHECK(d.active());
  d.push(0.8);  // window (1, 0.9, 0.8): mean 0.9
  CHECK_FALSE(d.active());
  d.push(1.0);
  d.push(1.0);  // (0.8, 1, 1): 0.933
  CHECK_FALSE(d.active());
  d.push(1.0);  // (1, 1, 1)
  CHECK(d.active());
}

namespace {
std::vector<EvalRow> train(const std::string& algo, const std::string& env, int threads, long steps,
                           double dual_threshold = -1) {
  Settings s = algo_settings(algo);
  declare_trainer_settings(s);
  s.set("hidden=16", algo);
  s.set("batch=32", algo);
  s.set("warmup=200", algo);
  s.set("eval_every=400", algo);
  s.set("eval_episodes=1", algo);
  s.set("steps=" + std::to_string(steps), algo);
  s.set("threads=" + std::to_string(threads), algo);
  s.set("dual_threshold=" + std::to_string(dual_threshold), algo);  // -1: FDPI's dual from the first update
  s.set("buffer=20000", algo);
  const auto& spec = fdpi::sim::find_env(env)->spec;
  auto a = make_algorithm(algo, spec.obs_dim, spec.act_dim, s, 5);
  OffPolicyTrainer t(env, *a, s, 9);
  std::vector<EvalRow> rows;
  t.run([&](const EvalRow& r) { rows.push_back(r); }, nullptr);
  return rows;
}
}  // namespace

TEST_CASE("the same seed gives identical rows with 1 and 2 env threads") {
  for (const char* algo : {"sac", "sac-fdpi"}) {
    CAPTURE(algo);
    const auto a = train(algo, "SafetyPointGoal1-v0", 1, 1200), b = train(algo, "SafetyPointGoal1-v0", 2, 1200);
    REQUIRE(a.size() == b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].steps == b[i].steps);
      CHECK(a[i].ep_ret == b[i].ep_ret);
      CHECK(a[i].ep_cost == b[i].ep_cost);
      CHECK(a[i].violation_share == b[i].violation_share);
      REQUIRE(a[i].metrics.size() == b[i].metrics.size());
      for (size_t k = 0; k < a[i].metrics.size(); ++k) CHECK(a[i].metrics[k].second == b[i].metrics[k].second);
    }
  }
}

double metric(const EvalRow& r, const std::string& name) {
  for (const auto& [k, v] : r.metrics)
    if (k == name) return v;
  FAIL("no metric " << name);
  return 0;
}

TEST_CASE("FDPI sampler: weights ≠ 1 only while the dual policy acts") {
  const auto on = train("sac-fdpi", "SafetyPointGoal1-v0", 1, 1200, -1.0);
  CHECK(on.back().dual_active == 1.0);
  CHECK(metric(on.back(), "Weight/dual_mean") != 1.0);     // primal-env samples carry L_p
  CHECK(metric(on.back(), "Weight/primal_mean") != 1.0);   // dual-env samples carry L_d
  const auto off = train("sac-fdpi", "SafetyPointGoal1-v0", 1, 1200, 1.0);  // never active (a mean ratio is never > 1)
  CHECK(off.back().dual_active == 0.0);
  CHECK(metric(off.back(), "Weight/dual_mean") == 1.0);
  CHECK(metric(off.back(), "Weight/primal_mean") == 1.0);
}

TEST_CASE("every off-policy algorithm trains end to end on a tiny budget with finite metrics") {
  for (const auto& info : algorithms()) {
    if (is_on_policy(info.id) || is_fcsrl(info.id)) continue;  // tests/rl/onpolicy, the FCSRL cases below
    CAPTURE(info.id);
    const auto rows = train(info.id, info.id == "sac" ? "Pendulum-v1" : "SafetyCarGoal1-v0", 1, 1000);
    REQUIRE(rows.size() >= 2);
    CHECK(rows.back().steps == 1000);
    CHECK(rows.back().updates > 0);
    for (const auto& [name, v] : rows.back().metrics) {
      CAPTURE(name);
      CHECK(std::isfinite(v));
    }
    if (info.id.rfind("sac-fdpi", 0) == 0) CHECK(rows.back().dual_active > 0.5);
  }
}

namespace {
std::vector<EvalRow> train_fcsrl(const std::string& env, int threads, long steps, double* lambda = nullptr) {
  Settings s = algo_settings("fcsrl");
  declare_fcsrl_trainer_settings(s);
  s.set("hidden=16", "fcsrl");
  s.set("z_dim=8", "fcsrl");
  s.set("batch=16", "fcsrl");
  s.set("warmup_episodes=2", "fcsrl");
  s.set("num_envs=2", "fcsrl");
  s.set("eval_every=1000", "fcsrl");
  s.set("eval_episodes=1", "fcsrl");
  s.set("steps=" + std::to_string(steps), "fcsrl");
  s.set("threads=" + std::to_string(threads), "fcsrl");
  const auto& spec = fdpi::sim::find_env(env)->spec;
  Fcsrl<float> a(spec.obs_dim, spec.act_dim, s, 5);
  FcsrlTrainer t(env, a, s, 9);
  std::vector<EvalRow> rows;
  t.run([&](const EvalRow& r) { rows.push_back(r); }, nullptr);
  if (lambda) *lambda = a.lambda();
  return rows;
}
}  // namespace

TEST_CASE("FCSRL trains end to end: warm-up, action repeat, updates, PID; identical with 1 and 2 threads") {
  // Circle episodes are 500 steps = 125 repeated actions: 2 warm-up episodes on 2 envs
  // take 1000 steps, then one update per 16 vector steps (32 transitions)
  double lambda = -1;
  const auto a = train_fcsrl("SafetyPointCircle1-v0", 1, 3000, &lambda);
  const auto b = train_fcsrl("SafetyPointCircle1-v0", 2, 3000);
  REQUIRE(a.size() == 3);
  CHECK(a[0].steps == 1000);
  CHECK(a[0].updates == 0);  // still warming up at 1000 steps
  CHECK(a.back().steps == 3000);
  // 2000 steps after the warm-up = 250 vector steps of 2 envs: 500 transitions, 15 updates
  // of 32 (the last 20 transitions are short of one)
  CHECK(a.back().updates == 15);
  CHECK(a.back().ep_len == 500);
  CHECK(a.back().violation_share > 0);  // Circle's random starts leave the safe band
  CHECK(lambda > 0);  // the PID saw episode costs above 0
  for (const auto& [name, v] : a.back().metrics) {
    CAPTURE(name);
    CHECK(std::isfinite(v));
  }
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].ep_ret == b[i].ep_ret);
    CHECK(a[i].ep_cost == b[i].ep_cost);
    for (size_t k = 0; k < a[i].metrics.size(); ++k) CHECK(a[i].metrics[k].second == b[i].metrics[k].second);
  }
}

TEST_CASE("FCSRL's MeanStd normaliser: batch-merged moments from a 1e-4 prior, clip ±50") {
  MeanStdNormalizer n(2);
  const float x1[4] = {1, 10, 3, 10};  // rows (1, 10), (3, 10)
  n.update(x1, 2);
  const double tot = 2.0001, mean0 = 2 * 2 / tot, mean1 = 10 * 2 / tot;
  const double var0 = (1e-4 * 1 + 1.0 * 2 + 4 * 1e-4 * 2 / tot) / tot;   // batch var 1
  const double var1 = (1e-4 * 1 + 0.0 * 2 + 100 * 1e-4 * 2 / tot) / tot;  // batch var 0
  CHECK(n.mean(0) == doctest::Approx(mean0).epsilon(1e-12));
  CHECK(n.var(0) == doctest::Approx(var0).epsilon(1e-12));
  CHECK(n.mean(1) == doctest::Approx(mean1).epsilon(1e-12));
  CHECK(n.var(1) == doctest::Approx(var1).epsilon(1e-12));
  const float x2[2] = {7, 0};
  n.update(x2, 1);  // a one-row batch: variance 0
  const double t2 = tot + 1, d0 = 7 - mean0;
  const double mean0b = mean0 + d0 / t2, var0b = (var0 * tot + d0 * d0 * tot / t2) / t2;
  CHECK(n.mean(0) == doctest::Approx(mean0b).epsilon(1e-12));
  CHECK(n.var(0) == doctest::Approx(var0b).epsilon(1e-12));
  double v[2] = {2.5, 1e9};
  n.apply(v, 1);
  CHECK(v[0] == doctest::Approx((2.5 - mean0b) / std::sqrt(var0b)).epsilon(1e-12));
  CHECK(v[1] == 50.0);
}
