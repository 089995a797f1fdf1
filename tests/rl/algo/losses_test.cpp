// Finite-difference checks of every loss of the SAC family, in double precision on small
// nets, against the analytic gradients the updates use (spec algorithms §11–§16).
#include <doctest/doctest.h>

#include "tests/rl/grad_check.hpp"

#include <algorithm>
#include <functional>
#include <map>

#include "rl/algo/dsac_t_pen.hpp"
#include "rl/algo/sac.hpp"
#include "rl/algo/sac_fdpi.hpp"
#include "rl/algo/sac_fpi.hpp"
#include "rl/algo/sac_lag.hpp"

using namespace fdpi::rl;
using fdpi::test::check_grad;
using fdpi::sim::Rng;
using M = Mat<double>;

namespace {
constexpr int kObs = 3, kAct = 2, kB = 6;

Settings small(Settings s) {
  s.set("hidden=8", "test");
  s.set("layers=2", "test");
  return s;
}

Batch<double> batch(uint64_t seed, double cost_share = 0.5) {
  Rng r(seed);
  Batch<double> b;
  b.resize(kB, kObs, kAct);
  for (int i = 0; i < kB; ++i) {
    for (int j = 0; j < kObs; ++j) b.x(i, j) = r.uniform(-1, 1), b.x2(i, j) = r.uniform(-1, 1);
    for (int j = 0; j < kAct; ++j) b.u(i, j) = r.uniform(-0.9, 0.9);
    b.r(i) = r.uniform(-1, 1);
    b.c(i) = r.uniform() < cost_share ? 1 : 0;
    b.d(i) = i == kB - 1 ? 1 : 0;
    b.lp(i) = r.uniform(-0.5, 0.5);
    b.ld(i) = r.uniform(-0.5, 0.5);
    b.dual(i) = i % 2;
  }
  return b;
}
M noise(uint64_t seed, int rows = kB) {
  Rng r(seed);
  M e(rows, kAct);
  for (Eigen::Index i = 0; i < e.size(); ++i) e.data()[i] = r.normal();
  return e;
}

}  // namespace

TEST_CASE("SAC: critic, actor and α losses") {
  Sac<double> a(kObs, kAct, small(sac_settings()), 1);
  const Batch<double> b = batch(2);
  Vec<double> y;
  a.target(b, y);
  // critic: L = mean (Q1 − y)²
  a.common().mse(a.q1(), b, y, nullptr, true);
  const auto gq = a.q1().net().grads();
  check_grad(a.q1().net().params(), gq, [&] { return a.common().mse(a.q1(), b, y, nullptr, false); });
  // actor: L = mean(α log π − min Q) through the reparameterised sample
  const M eps = noise(3);
  a.policy_loss(b, eps, true);
  const auto gp = a.common().pi().net().grads();
  check_grad(a.common().pi().net().params(), gp, [&] { return a.policy_loss(b, eps, false); });
  // α: the first Adam step moves log α by lr against the sign of ∂L/∂log α = −(mean log π − |A|)
  const double before = a.common().log_alpha().value;
  a.common().alpha_step(-5.0);  // mean log π = −5 < H_target = −2: ∂L/∂log α = 3 > 0
  CHECK(a.common().log_alpha().value == doctest::Approx(before - 1e-4).epsilon(1e-9));
}

TEST_CASE("SAC target: y = r + (1 − d)γ(min Q̄(x', a') − α log π(a'|x'))") {
  Sac<double> a(kObs, kAct, small(sac_settings()), 4);
  const Batch<double> b = batch(5);
  const M eps = noise(6);
  Vec<double> y, q1, q2;
  a.common().sac_target(b, b.r, {&a.q1(), &a.q2(), SacCommon<double>::Reduce::Min}, eps, y);
  // recompute by hand from the target nets
  a.common().pi().sample(b.x2, eps);
  const M u2 = a.common().pi().action();
  const Vec<double> logp = a.common().pi().log_prob();
  q1 = a.q1().forward_target(b.x2, u2).col(0);
  q2 = a.q2().forward_target(b.x2, u2).col(0);
  for (int i = 0; i < kB; ++i) {
    const double expect = b.r(i) + (1 - b.d(i)) * 0.99 * (std::min(q1(i), q2(i)) - 1.0 * logp(i));
    CHECK(y(i) == doctest::Approx(expect).epsilon(1e-12));
  }
}

TEST_CASE("SAC-Lag: cost critic, policy loss with λ, and the delayed multiplier step") {
  SacLag<double> a(kObs, kAct, small(sac_lag_settings()), 7);
  const Batch<double> b = batch(8);
  Vec<double> yq, yg;
  a.targets(b, noise(9), yq, yg);
  a.common().mse(a.g1(), b, yg, nullptr, true);
  const auto gg = a.g1().net().grads();
  check_grad(a.g1().net().params(), gg, [&] { return a.common().mse(a.g1(), b, yg, nullptr, false); });
  a.lambda().value = 0.7;
  const M eps = noise(10);
  a.policy_loss(b, eps, true);
  const auto gp = a.common().pi().net().grads();
  check_grad(a.common().pi().net().params(), gp, [&] { return a.policy_loss(b, eps, false); });
  // multiplier: updates 0, 10, 20 step λ; the others do not; λ stays ≥ 0
  SacLag<double> c(kObs, kAct, small(sac_lag_settings()), 7);
  Metrics m;
  std::vector<double> lams;
  for (int k = 0; k < 12; ++k) {
    c.update(b, m);
    lams.push_back(c.lambda().value);
  }
  for (int k = 1; k < 10; ++k) CHECK(lams[k] == lams[0]);
  CHECK(lams[10] != lams[9]);
  CHECK(lams[11] == lams[10]);
  for (double l : lams) CHECK(l >= 0.0);
}

TEST_CASE("CDF loss with importance weights (eq. 9) and its clipped target") {
  SacFpi<double> a(kObs, kAct, small(sac_fpi_settings()), 11);
  const Batch<double> b = batch(12);
  a.targets(b, noise(13));
  const Vec<double>& y = a.target_g();
  // target by hand: c + (1−d)(1−c)γ_c·clip(max Ḡ(x', a'), 0, 1)
  Vec<double> g1 = a.g1().forward_target(b.x2, a.common().next_action()).col(0);
  Vec<double> g2 = a.g2().forward_target(b.x2, a.common().next_action()).col(0);
  for (int i = 0; i < kB; ++i) {
    const double expect = b.c(i) + (1 - b.d(i)) * (1 - b.c(i)) * 0.97 * std::clamp(std::max(g1(i), g2(i)), 0.0, 1.0);
    CHECK(y(i) == doctest::Approx(expect).epsilon(1e-12));
  }
  Vec<double> w(kB);
  for (int i = 0; i < kB; ++i) w(i) = std::exp(b.ld(i));
  a.common().mse(a.g1(), b, y, &w, true);
  const auto gg = a.g1().net().grads();
  check_grad(a.g1().net().params(), gg, [&] { return a.common().mse(a.g1(), b, y, &w, false); });
}

TEST_CASE("g_target: the G target's twin reduction is max (reference), mean or min, by hand") {
  const Batch<double> b = batch(12, 0.3);
  double gap = 0;
  for (const char* name : {"max", "mean", "min"}) {
    Settings s = small(sac_fpi_settings());
    s.set(std::string("g_target=") + name, "test");
    SacFpi<double> a(kObs, kAct, s, 11);  // the same seed: the same twins whatever the reduction
    a.targets(b, noise(13));
    const Vec<double>& y = a.target_g();
    Vec<double> g1 = a.g1().forward_target(b.x2, a.common().next_action()).col(0);
    Vec<double> g2 = a.g2().forward_target(b.x2, a.common().next_action()).col(0);
    for (int i = 0; i < kB; ++i) {
      const double red = std::string(name) == "max"    ? std::max(g1(i), g2(i))
                         : std::string(name) == "mean" ? 0.5 * (g1(i) + g2(i))
                                                       : std::min(g1(i), g2(i));
      const double expect = b.c(i) + (1 - b.d(i)) * (1 - b.c(i)) * 0.97 * std::clamp(red, 0.0, 1.0);
      CHECK(y(i) == doctest::Approx(expect).epsilon(1e-12));
      gap = std::max(gap, std::abs(g1(i) - g2(i)));
    }
  }
  CHECK(gap > 1e-3);  // the twins differ, so the three reductions are told apart
  // g_clip=upper: the bootstrap is capped at 1 only; a negative reduced value passes through
  // (network seeds tried until a batch has one, so the two clips are told apart)
  int negative = 0;
  for (uint64_t seed = 11; seed < 60 && negative == 0; ++seed) {
    Settings s = small(sac_fpi_settings());
    s.set("g_clip=upper", "test");
    s.set("g_target=min", "test");
    SacFpi<double> a(kObs, kAct, s, seed);
    a.targets(b, noise(13));
    Vec<double> g1 = a.g1().forward_target(b.x2, a.common().next_action()).col(0);
    Vec<double> g2 = a.g2().forward_target(b.x2, a.common().next_action()).col(0);
    for (int i = 0; i < kB; ++i) {
      const double red = std::min(g1(i), g2(i));
      negative += red < 0 && b.c(i) == 0 && b.d(i) == 0;
      const double expect = b.c(i) + (1 - b.d(i)) * (1 - b.c(i)) * 0.97 * std::min(red, 1.0);
      CHECK(a.target_g()(i) == doctest::Approx(expect).epsilon(1e-12));
    }
  }
  CHECK(negative > 0);
  Settings bad = small(sac_fpi_settings());
  CHECK_THROWS_WITH_AS(bad.set("g_target=median", "test"), doctest::Contains("mean (1)"), std::exception);
}

TEST_CASE("FPI four-region policy loss: every region present, gradient by finite differences") {
  // probe the G values of this seed to place ε and c_g so that all four regions occur
  Settings s = small(sac_fpi_settings());
  const Batch<double> probe_b = batch(14, 0.0);
  const M eps = noise(15, kB);
  std::vector<double> g;
  {
    SacFpi<double> p(kObs, kAct, s, 16);
    p.policy_loss(probe_b, eps, nullptr, false, false);
    for (int i = 0; i < kB; ++i) g.push_back(p.common().policy_values()(i, 1));
  }
  std::vector<double> sorted = g;
  std::sort(sorted.begin(), sorted.end());
  // ε between the 4th and 5th smallest; c_g reaching below the 2nd smallest
  const double e = 0.5 * (sorted[3] + sorted[4]);
  // (the untrained G of this seed is negative: the test widens ε's user-facing range (0, 1))
  s.def("epsilon", e, "test threshold", real(-10, 10));
  s.set("cg0=" + std::to_string(e - 0.5 * (sorted[1] + sorted[2])), "test");
  SacFpi<double> a(kObs, kAct, s, 16);
  a.lambda1().value = 0.4;
  a.lambda2().value = 1.3;
  Batch<double> b = probe_b;
  // make the sample with the largest G violating
  const int vio = int(std::max_element(g.begin(), g.end()) - g.begin());
  b.c(vio) = 1;
  int feasible = 0, critical = 0, infeasible = 0;
  for (int i = 0; i < kB; ++i) {
    if (i == vio) continue;
    if (g[i] < e && g[i] >= e - (e - 0.5 * (sorted[1] + sorted[2]))) ++critical;
    else if (g[i] < e) ++feasible;
    else ++infeasible;
  }
  CHECK(feasible > 0);
  CHECK(critical > 0);
  CHECK(infeasible > 0);
  Vec<double> w(kB);
  for (int i = 0; i < kB; ++i) w(i) = std::exp(b.ld(i));
  a.policy_loss(b, eps, &w, false, true);
  const auto gp = a.common().pi().net().grads();
  check_grad(a.common().pi().net().params(), gp, [&] { return a.policy_loss(b, eps, &w, false, false); });
  // the paper's two-region loss (eq. 11) too
  a.policy_loss(b, eps, &w, true, true);
  const auto g2 = a.common().pi().net().grads();
  check_grad(a.common().pi().net().params(), g2, [&] { return a.policy_loss(b, eps, &w, true, false); });
}

TEST_CASE("fit_g (analyze g-fit): only the G twins and their targets move; the fixed points y = 1 and y = 0") {
  Settings s = small(sac_fpi_settings());
  s.set("lr=0.01", "test");
  SacFpi<double> a(kObs, kAct, s, 21);
  Batch<double> b = batch(22);
  for (int i = 0; i < kB; ++i) b.c(i) = i % 2, b.d(i) = 1;  // violating (y = 1) or terminal (y = 0)
  std::map<std::string, std::vector<double>> before;
  for (auto& [name, v] : a.parameters()) before[name].assign(v->begin(), v->end());
  double first = a.fit_g(b), last = first;
  for (int k = 0; k < 400; ++k) last = a.fit_g(b);
  for (auto& [name, v] : a.parameters()) {
    const bool moved = std::vector<double>(v->begin(), v->end()) != before[name];
    CAPTURE(name);
    CHECK(moved == (name == "g1" || name == "g2" || name == "g1_target" || name == "g2_target"));
  }
  CHECK(last < 1e-3 * first);
  Vec<double> g;
  a.feasibility(b.x, b.u, g);  // max(G1, G2) at the stored actions
  for (int i = 0; i < kB; ++i) CHECK(g(i) == doctest::Approx(double(b.c(i))).epsilon(0.05));
}

TEST_CASE("FPI adaptive parameters: λ1, λ2 ≥ 0, c_g moves by one Adam step") {
  SacFpi<double> a(kObs, kAct, small(sac_fpi_settings()), 17);
  const Batch<double> b = batch(18);
  Metrics m;
  const double cg0 = a.log_cg().value;
  a.update(b, m);
  CHECK(a.lambda1().value >= 0);
  CHECK(a.lambda2().value >= 0);
  // Adam's first step has magnitude lr (or 0 when the "gradient" is 0)
  const double d = std::abs(a.log_cg().value - cg0);
  CHECK((d == doctest::Approx(1e-4).epsilon(1e-6) || d == 0.0));
  CHECK(a.feasible_ratio() >= 0);
  CHECK(a.feasible_ratio() <= 1);
}

TEST_CASE("dual policy loss with both KL terms (eq. 12), and the dual CDF with w_d") {
  for (bool paper : {false, true}) {
    CAPTURE(paper);
    SacFdpi<double> a(kObs, kAct, small(sac_fdpi_settings()), 19, paper);
    const Batch<double> b = batch(20);
    a.weights(b);
    a.lambda3().value = 0.6;
    a.lambda4().value = 1.7;
    const M ed = noise(21), ep = noise(22);
    double kdp = 0, kpd = 0;
    a.dual_policy_loss(b, ed, ep, true, kdp, kpd);
    const auto gd = a.dual_policy().net().grads();
    check_grad(a.dual_policy().net().params(), gd, [&] {
      double x, y;
      return a.dual_policy_loss(b, ed, ep, false, x, y);
    });
    // dual CDF target uses min Ḡ_d and a'_d ~ π_d; its weighted loss
    a.dual_target(b, noise(23));
    Vec<double> yd = a.gd1().forward_target(b.x2, b.u).col(0);  // (just exercises the target net)
    (void)yd;
    Vec<double> y(kB);
    a.dual_target(b, noise(23));
    // loss gradient
    const Vec<double> wd = a.dual_weights();
    Vec<double> tgt(kB);
    for (int i = 0; i < kB; ++i) tgt(i) = 0.3 * i - 0.2;
    a.k().mse(a.gd1(), b, tgt, &wd, true);
    const auto gg = a.gd1().net().grads();
    check_grad(a.gd1().net().params(), gg, [&] { return a.k().mse(a.gd1(), b, tgt, &wd, false); });
  }
}

TEST_CASE("FDPI weights: w_p = exp(L_d), w_d = exp(L_p); the paper's adds the current ratio") {
  SacFdpi<double> a(kObs, kAct, small(sac_fdpi_settings()), 24, false);
  const Batch<double> b = batch(25);
  a.weights(b);
  for (int i = 0; i < kB; ++i) {
    CHECK(a.primal_weights()(i) == doctest::Approx(std::exp(b.ld(i))));
    CHECK(a.dual_weights()(i) == doctest::Approx(std::exp(b.lp(i))));
  }
  SacFdpi<double> p(kObs, kAct, small(sac_fdpi_settings()), 24, true);
  p.weights(b);
  int changed = 0;
  for (int i = 0; i < kB; ++i) {
    if (b.dual(i) > 0) changed += std::abs(p.primal_weights()(i) - std::exp(b.ld(i))) > 1e-9;
    else changed += std::abs(p.dual_weights()(i) - std::exp(b.lp(i))) > 1e-9;
  }
  CHECK(changed == kB);
}

TEST_CASE("DSAC-T-Pen critic loss: gradient of the stop-gradient surrogate; penalised targets") {
  DsacTPen<double> a(kObs, kAct, small(dsac_t_pen_settings()), 26);
  const Batch<double> b = batch(27);
  M zeta(kB, 2);
  Rng r(28);
  for (Eigen::Index i = 0; i < zeta.size(); ++i) zeta.data()[i] = 4 * r.normal();  // some beyond the clip
  a.targets(b, noise(29), zeta);
  a.critic_loss(a.q1(), b, 1.3, true);
  const auto g = a.q1().net().grads();
  check_grad(a.q1().net().params(), g, [&] { return a.critic_loss(a.q1(), b, 1.3, false, true); });
  // y_μ − y_z only differs by the clipped noise term; both carry r − c
  const M eps = noise(30);
  a.targets(b, eps, M::Zero(kB, 2));
  for (int i = 0; i < kB; ++i) CHECK(a.y_mu()(i) == doctest::Approx(a.y_z()(i)));
  // policy loss
  a.policy_loss(b, eps, true);
  const auto gp = a.common().pi().net().grads();
  check_grad(a.common().pi().net().params(), gp, [&] { return a.policy_loss(b, eps, false); });
}
