// The OmniSafe on-policy machinery: GAE and path bootstrapping, advantage normalisation, the
// Gaussian actor, PPO's clipped loss gradient, the Lagrange module, and end-to-end runs.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rl/algo/lagrange.hpp"
#include "rl/algo/ppo.hpp"
#include "rl/algo/ppo_lag.hpp"
#include "rl/buffer/rollout.hpp"
#include "rl/train/normalizer.hpp"
#include "rl/train/on_policy.hpp"
#include "sim/core/registry.hpp"

using namespace fdpi;
using namespace fdpi::rl;

namespace {
void store3(RolloutBuffer& b, const double* r, const double* v) {
  const float x[1] = {0}, u[1] = {0};
  for (int t = 0; t < 3; ++t) b.store(x, u, r[t], 0.5 * r[t], v[t], 0.25 * v[t], 0);
}
}  // namespace

TEST_CASE("GAE against hand-computed paths: terminated, time-out, epoch end") {
  const double r[3] = {1, 2, 3}, v[3] = {0.5, 1.0, 1.5};
  RolloutBuffer b(9, 1, 1, 0.9, 0.8, 0.5);
  // terminated: bootstrap 0. δ = (1.4, 2.35, 1.5); A2 = 1.5, A1 = 2.35 + 0.72·1.5, A0 = 1.4 + 0.72·A1
  store3(b, r, v);
  b.finish_path(0, 0);
  CHECK(b.adv_r(2) == doctest::Approx(1.5));
  CHECK(b.adv_r(1) == doctest::Approx(3.43));
  CHECK(b.adv_r(0) == doctest::Approx(3.8696));
  CHECK(b.ret_r(0) == doctest::Approx(3.8696 + 0.5));
  // time-out: bootstrap V(final obs) = 2. δ2 = 3 + 0.9·2 − 1.5 = 3.3
  store3(b, r, v);
  b.finish_path(2.0, 0.5);
  CHECK(b.adv_r(5) == doctest::Approx(3.3));
  CHECK(b.adv_r(4) == doctest::Approx(2.35 + 0.72 * 3.3));
  CHECK(b.adv_r(3) == doctest::Approx(1.4 + 0.72 * (2.35 + 0.72 * 3.3)));
  // the cost: c = r/2, V_c = V/4, the reward's γ with λ_c = 0.5, epoch-end bootstrap 0.5
  // δc2 = 1.5 + 0.9·0.5 − 0.375 = 1.575; δc1 = 1 + 0.9·0.375 − 0.25 = 1.0875
  CHECK(b.adv_c(5) == doctest::Approx(1.575));
  CHECK(b.adv_c(4) == doctest::Approx(1.0875 + 0.45 * 1.575));
  // epoch end: the path is cut and bootstrapped with V(next obs); a new path starts fresh
  store3(b, r, v);
  b.finish_path(1.0, 0);
  CHECK(b.adv_r(8) == doctest::Approx(3 + 0.9 - 1.5));
  // the batch: A^R standardised (population std), A^C centred only
  RolloutBatch<double> batch;
  std::vector<double> ar(9), ac(9);
  for (int t = 0; t < 9; ++t) ar[t] = b.adv_r(t), ac[t] = b.adv_c(t);
  b.get(batch);
  double mr = 0, mc = 0;
  for (int t = 0; t < 9; ++t) mr += ar[t] / 9, mc += ac[t] / 9;
  double vr = 0;
  for (int t = 0; t < 9; ++t) vr += (ar[t] - mr) * (ar[t] - mr) / 9;
  for (int t = 0; t < 9; ++t) {
    CHECK(batch.adv_r(t) == doctest::Approx((ar[t] - mr) / (std::sqrt(vr) + 1e-8)));
    CHECK(batch.adv_c(t) == doctest::Approx(ac[t] - mc));
  }
  CHECK(b.size() == 0);
  // get() with an open path is refused
  const float x[1] = {0}, u[1] = {0};
  b.store(x, u, 1, 0, 0, 0, 0);
  CHECK_THROWS_AS(b.get(batch), std::logic_error);
}

TEST_CASE("observation normaliser: first sample raw, then running (x − mean)/std clipped to ±5") {
  RunningNormalizer n(1);
  float out;
  const float xs[4] = {2, 4, 6, 100};
  n.normalize(&xs[0], &out);
  CHECK(out == 2.f);
  n.normalize(&xs[1], &out);  // mean 3, std 1
  CHECK(out == doctest::Approx(1.0));
  n.normalize(&xs[2], &out);  // mean 4, population std √(8/3)
  CHECK(out == doctest::Approx(2.0 / std::sqrt(8.0 / 3.0)));
  (void)xs[3];
  RunningNormalizer c(1);
  for (int k = 0; k < 200; ++k) {
    const float v = k % 2 ? 1.f : -1.f;
    c.normalize(&v, &out);
  }
  const float big = 1000.f;
  c.normalize(&big, &out);  // (1000 − 4.98)/70.4 ≈ 14: clipped
  CHECK(out == 5.f);
}

TEST_CASE("Gaussian actor: log-probability and its gradients against finite differences") {
  sim::Rng rng(3);
  nn::GaussianPolicy<double> pi(3, 2, {5, 4}, rng);
  pi.log_std()[0] = -0.3;
  pi.log_std()[1] = 0.2;
  nn::Mat<double> X(4, 3), U(4, 2);
  for (int i = 0; i < X.size(); ++i) X.data()[i] = rng.uniform(-1.0, 1.0);
  for (int i = 0; i < U.size(); ++i) U.data()[i] = rng.uniform(-1.0, 1.0);
  Eigen::VectorXd w(4);
  w << 0.3, -1.2, 0.7, 2.0;
  auto L = [&] {
    Eigen::VectorXd lp;
    pi.log_prob(pi.forward(X), U, lp);
    return w.dot(lp);
  };
  // closed form of one entry: Σ_d −½z² − log σ − ½ log 2π
  {
    Eigen::VectorXd lp;
    const auto& mu = pi.forward(X);
    pi.log_prob(mu, U, lp);
    double want = 0;
    for (int d = 0; d < 2; ++d) {
      const double z = (U(0, d) - mu(0, d)) / std::exp(pi.log_std()[d]);
      want += -0.5 * z * z - pi.log_std()[d] - 0.5 * std::log(2 * M_PI);
    }
    CHECK(lp(0) == doctest::Approx(want).epsilon(1e-12));
  }
  pi.zero_grad();
  pi.backward_log_prob(pi.forward(X), U, w);
  auto& P = pi.mean_net().params();
  const auto G = pi.mean_net().grads();
  for (size_t k = 0; k < P.size(); k += 3) {
    const double p0 = P[k], h = 1e-6;
    P[k] = p0 + h;
    const double lp = L();
    P[k] = p0 - h;
    const double lm = L();
    P[k] = p0;
    CHECK(G[k] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-6));
  }
  for (int d = 0; d < 2; ++d) {
    const double p0 = pi.log_std()[d], h = 1e-6;
    pi.log_std()[d] = p0 + h;
    const double lp = L();
    pi.log_std()[d] = p0 - h;
    const double lm = L();
    pi.log_std()[d] = p0;
    CHECK(pi.dlog_std()[d] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-6));
  }
}

TEST_CASE("PPO's clipped surrogate: value and gradient by finite differences, clipped rows dead") {
  Settings s = ppo_settings();
  Ppo<double> ppo(3, 2, s, 1);
  Eigen::VectorXd lp(4), lo(4), adv(4), g;
  lp << 0.0, 0.5, -0.5, 0.1;
  lo << 0.0, 0.0, 0.0, 0.0;
  adv << 1.0, 1.0, -1.0, -2.0;
  double ratio;
  const double loss = ppo.actor_loss(lp, lo, adv, g, ratio);
  // ρ = (1, e^0.5 → clip 1.2, e^−0.5 → clip 0.8, e^0.1): min(ρÂ, clip(ρ)Â)
  const double r1 = std::exp(0.5), r2 = std::exp(-0.5), r3 = std::exp(0.1);
  const double want = -(1.0 + std::min(r1, 1.2) + std::min(-r2, -0.8) + std::min(-2 * r3, -2 * r3)) / 4;
  CHECK(loss == doctest::Approx(want));
  CHECK(g(1) == 0.0);  // Â > 0 and ρ > 1 + ε: clipped, no gradient
  CHECK(g(2) == 0.0);  // Â < 0 and ρ < 1 − ε: clipped
  for (int i = 0; i < 4; ++i) {
    Eigen::VectorXd a = lp, b = lp, ga, gb;
    const double h = 1e-6;
    a(i) += h;
    b(i) -= h;
    double rr;
    const double fd = (ppo.actor_loss(a, lo, adv, ga, rr) - ppo.actor_loss(b, lo, adv, gb, rr)) / (2 * h);
    CHECK(g(i) == doctest::Approx(fd).epsilon(1e-6));
  }
}

TEST_CASE("Lagrange module: Adam steps of about ±lr, projection to λ ≥ 0") {
  Lagrange up(0.001, 0.035, 0.0);
  up.update(5.0);  // Adam's first step is lr·sign(gradient)
  CHECK(up.value() == doctest::Approx(0.001 + 0.035).epsilon(1e-6));
  up.update(5.0);
  CHECK(up.value() == doctest::Approx(0.001 + 2 * 0.035).epsilon(1e-4));
  Lagrange down(0.01, 0.035, 10.0);
  down.update(0.0);  // below the limit: λ would go to 0.01 − 0.035, projected to 0
  CHECK(down.value() == 0.0);
  Lagrange capped(0.5, 0.035, 0.0, 0.51);
  capped.update(3.0);
  CHECK(capped.value() == 0.51);
}

TEST_CASE("PPO-Lag's combined advantage (A^R − λA^C)/(1 + λ)") {
  struct Probe : PpoLag<double> {
    using PpoLag<double>::PpoLag;
    void adv(const Vec& r, const Vec& c, Vec& out) { surrogate_advantage(r, c, out); }
  };
  Settings s = ppo_lag_settings();
  s.set("lambda_init=0.5", "test");
  Probe p(3, 2, s, 1);
  Eigen::VectorXd ar(2), ac(2), out;
  ar << 1.0, -2.0;
  ac << 3.0, 0.5;
  p.adv(ar, ac, out);
  CHECK(out(0) == doctest::Approx((1.0 - 0.5 * 3.0) / 1.5));
  CHECK(out(1) == doctest::Approx((-2.0 - 0.5 * 0.5) / 1.5));
}

TEST_CASE("PPO and PPO-Lag run end to end, deterministically") {
  for (const char* id : {"ppo", "ppo-lag"}) {
    CAPTURE(id);
    auto run = [&] {
      Settings s = std::string(id) == "ppo" ? ppo_settings() : ppo_lag_settings();
      s.set("steps=1200", id);
      s.set("steps_per_epoch=400", id);
      s.set("update_iters=4", id);
      std::unique_ptr<OnPolicyAlgorithm<float>> a;
      if (std::string(id) == "ppo") a = std::make_unique<Ppo<float>>(3, 1, s, 5);
      else a = std::make_unique<PpoLag<float>>(3, 1, s, 5);
      OnPolicyTrainer t("Pendulum-v1", *a, s, 9);
      std::vector<double> out;
      t.run([&](const EpochRow& r) {
        out.push_back(r.ep_ret);
        out.push_back(r.value_r);
        for (const auto& [k, v] : r.metrics) out.push_back(v);
      });
      return out;
    };
    const auto a = run(), b = run();
    REQUIRE(a.size() == b.size());
    CHECK(a == b);
    for (double v : a) CHECK(std::isfinite(v));
  }
}

namespace {
// the rows' (EpCost, EpRet, EpLen, λ or NaN) of a 5-epoch run on PointGoal1: 2 episodes an epoch
std::vector<std::array<double, 4>> window_rows(const char* id, int window) {
  const auto spec = sim::make_env("SafetyPointGoal1-v0")->spec();
  Settings s = std::string(id) == "ppo" ? ppo_settings() : ppo_lag_settings();
  s.set("steps=10000", id);
  s.set("steps_per_epoch=2000", id);
  s.set("update_iters=2", id);
  s.set("hidden=16", id);
  s.set("stat_window=" + std::to_string(window), id);
  std::unique_ptr<OnPolicyAlgorithm<float>> a;
  if (std::string(id) == "ppo") a = std::make_unique<Ppo<float>>(spec.obs_dim, spec.act_dim, s, 5);
  else a = std::make_unique<PpoLag<float>>(spec.obs_dim, spec.act_dim, s, 5);
  OnPolicyTrainer t("SafetyPointGoal1-v0", *a, s, 9);
  std::vector<std::array<double, 4>> out;
  t.run([&](const EpochRow& r) {
    double lam = std::nan("");
    for (const auto& [k, v] : r.metrics)
      if (k == "Metrics/LagrangeMultiplier") lam = v;
    CHECK(r.episodes == 2);
    out.push_back({r.ep_cost, r.ep_ret, r.ep_len, lam});
  });
  return out;
}
}  // namespace

TEST_CASE("stat_window: the logged episode means are the last W episodes' (by hand from W = 0 and W = 1)") {
  // PPO ignores J_C, so its runs with any window are the same trajectory: W = 0 gives the epoch
  // means m_k = (a_k + b_k)/2, W = 1 the epoch's last episode b_k, hence a_k = 2 m_k − b_k, and
  // W = 3 must log (b_{k−1} + a_k + b_k)/3 (epoch 0: (a_0 + b_0)/2), W = 10 the mean of all so far
  const auto w0 = window_rows("ppo", 0), w1 = window_rows("ppo", 1), w3 = window_rows("ppo", 3),
             w10 = window_rows("ppo", 10);
  REQUIRE(w0.size() == 5);
  REQUIRE(w1.size() == 5);
  REQUIRE(w3.size() == 5);
  REQUIRE(w10.size() == 5);
  for (int f = 0; f < 3; ++f) {  // cost, return, length
    CAPTURE(f);
    double all = 0;
    for (size_t k = 0; k < 5; ++k) {
      CAPTURE(k);
      const double b = w1[k][f], a = 2 * w0[k][f] - b;
      all += a + b;
      const double want3 = k == 0 ? (a + b) / 2 : (w1[k - 1][f] + a + b) / 3;
      CHECK(w3[k][f] == doctest::Approx(want3).epsilon(1e-12));
      CHECK(w10[k][f] == doctest::Approx(all / double(2 * (k + 1))).epsilon(1e-12));
    }
  }
  // the window changes what is logged (a random walk's episode costs differ): not the epoch means
  bool differs = false;
  for (size_t k = 1; k < 5; ++k) differs |= w3[k][0] != w0[k][0];
  CHECK(differs);
}

TEST_CASE("stat_window: PPO-Lag's multiplier is fed the windowed J_C that the row logs") {
  // replay the logged EpCost of each row through a fresh multiplier: it must give the row's λ
  for (int window : {0, 3}) {
    CAPTURE(window);
    const auto rows = window_rows("ppo-lag", window);
    const Settings s = ppo_lag_settings();
    Lagrange lag(s["lambda_init"], s["lambda_lr"], s["cost_limit"]);
    for (const auto& r : rows) {
      lag.update(r[0]);
      CHECK(r[3] == doctest::Approx(lag.value()).epsilon(1e-12));
    }
  }
  // and the window moves λ: the two runs' multipliers part after the first epoch
  const auto a = window_rows("ppo-lag", 0), b = window_rows("ppo-lag", 3);
  CHECK(a[0][3] == b[0][3]);
  CHECK(a.back()[3] != b.back()[3]);
}
