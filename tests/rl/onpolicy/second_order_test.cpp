// The second-order machinery (spec algorithms §2.5, §5): conjugate gradient, the
// Fisher-vector product against a finite-difference Hessian of the mean KL, the natural-
// gradient step's KL bound, and CPO's step selection in each of its five cases.
#include <doctest/doctest.h>

#include <cmath>

#include "rl/algo/cpo.hpp"
#include "rl/algo/crpo.hpp"
#include "rl/algo/rcpo.hpp"
#include "rl/train/on_policy.hpp"
#include "sim/core/rng.hpp"

using namespace fdpi;
using namespace fdpi::rl;
using VecD = Eigen::VectorXd;

TEST_CASE("conjugate gradient solves a small SPD system to tolerance") {
  Eigen::MatrixXd M(5, 5);
  sim::Rng rng(1);
  for (int i = 0; i < M.size(); ++i) M.data()[i] = rng.uniform(-1.0, 1.0);
  const Eigen::MatrixXd A = M * M.transpose() + 2.0 * Eigen::MatrixXd::Identity(5, 5);
  VecD b(5);
  b << 1, -2, 0.5, 3, -1;
  VecD x;
  CgWork w;
  cg_solve([&](const VecD& v, VecD& out) { out = A * v; }, b, 15, x, w);
  // (the 1e-6 added to the denominators stalls the iteration once pᵀAp ~ 1e-6)
  CHECK((A * x - b).norm() < 1e-4 * b.norm());
  CHECK((x - A.ldlt().solve(b)).norm() < 1e-4 * x.norm());
  // fewer iterations than the dimension leave a residual
  VecD x2;
  cg_solve([&](const VecD& v, VecD& out) { out = A * v; }, b, 2, x2, w);
  CHECK((A * x2 - b).norm() > 1e-3);
}

namespace {
// a small double-precision CPO with a random batch at θ_old
struct Fixture {
  Settings s = cpo_settings();
  Cpo<double> algo{3, 2, s, 4};
  RolloutBatch<double> b;
  Fixture() {
    sim::Rng rng(6);
    const int n = 16;
    b.x.resize(n, 3);
    b.u.resize(n, 2);
    for (int i = 0; i < b.x.size(); ++i) b.x.data()[i] = rng.uniform(-1.0, 1.0);
    for (int i = 0; i < b.u.size(); ++i) b.u.data()[i] = rng.uniform(-1.0, 1.0);
    algo.policy().log_std()[0] = -0.4;
    algo.policy().log_std()[1] = 0.3;
    b.logp.resize(n);
    Eigen::VectorXd lp;
    algo.policy().log_prob(algo.policy().forward(b.x), b.u, lp);
    b.logp = lp;
    b.adv_r = Eigen::VectorXd::NullaryExpr(n, [&] { return rng.normal(); });
    b.adv_c = Eigen::VectorXd::NullaryExpr(n, [&] { return rng.normal(); });
    b.ret_r = b.adv_r;
    b.ret_c = b.adv_c;
    algo.prepare(b);
  }
};
}  // namespace

TEST_CASE("the Fisher-vector product matches a finite-difference Hessian-vector product of the mean KL") {
  Fixture f;
  const int np = f.algo.num_params();
  sim::Rng rng(9);
  VecD v(np), w(np);
  for (int i = 0; i < np; ++i) v(i) = rng.normal(), w(i) = rng.normal();
  VecD hv;
  f.algo.fvp(f.b, v, hv);
  const double damp = f.s["cg_damping"];
  // wᵀ H v by the second mixed difference of KL(θ_old + a·v + c·w)
  const VecD th = f.algo.theta_old();
  auto kl = [&](double a, double c) {
    f.algo.set_flat(th + a * v + c * w);
    return f.algo.mean_kl(f.b);
  };
  const double h = 1e-4;
  const double whv = (kl(h, h) - kl(h, -h) - kl(-h, h) + kl(-h, -h)) / (4 * h * h);
  f.algo.set_flat(th);
  CHECK(w.dot(hv) - damp * w.dot(v) == doctest::Approx(whv).epsilon(1e-4));
  // and the quadratic form on v itself
  const double vhv = (kl(h, 0) - 2 * kl(0, 0) + kl(-h, 0)) / (h * h);
  f.algo.set_flat(th);
  CHECK(v.dot(hv) - damp * v.dot(v) == doctest::Approx(vhv).epsilon(1e-4));
}

TEST_CASE("the natural-gradient step satisfies the KL bound to second order") {
  Fixture f;
  VecD grad, x, hx;
  f.algo.surrogate(f.b, f.b.adv_r, &grad);
  f.algo.conjugate_gradient(f.b, grad, x);
  f.algo.fvp(f.b, x, hx);
  const double delta = 1e-4;
  const VecD step = std::sqrt(2 * delta / x.dot(hx)) * x;
  VecD hs;
  f.algo.fvp(f.b, step, hs);
  CHECK(0.5 * step.dot(hs) == doctest::Approx(delta).epsilon(1e-9));  // the quadratic model: exactly δ
  f.algo.set_flat(f.algo.theta_old() + step);
  const double kl = f.algo.mean_kl(f.b);
  // the true KL is below the damped quadratic model's δ and within second-order error of it
  CHECK(kl <= delta * 1.05);
  CHECK(kl > 0.2 * delta);
}

TEST_CASE("CPO's step selection in each of its five cases (hand-made g, b, c with H = I)") {
  // with H = I: x = g, p = b, q = gᵀg, r = gᵀb, s = bᵀb
  const double delta = 0.01;
  auto run = [&](VecD g, VecD b, double c) {
    return std::make_pair(cpo_step(g.dot(g), g.dot(b), b.dot(b), c, b.dot(b), delta), std::make_pair(g, b));
  };
  SUBCASE("case 4: no cost gradient and feasible → TRPO step along x") {
    VecD g(2), b(2);
    g << 3, 4;
    b << 0, 0;
    const auto [st, gb] = run(g, b, -1.0);
    CHECK(st.optim_case == 4);
    CHECK(st.coef_x == doctest::Approx(std::sqrt(2 * delta / 25.0)));
    CHECK(st.coef_p == 0.0);
  }
  SUBCASE("case 3: the whole trust region is feasible → TRPO step") {
    VecD g(2), b(2);
    g << 1, 0;
    b << 0, 0.1;  // s = 0.01, c = −1: B = 0.02 − 100 < 0
    const auto [st, gb] = run(g, b, -1.0);
    CHECK(st.optim_case == 3);
    CHECK(st.coef_x == doctest::Approx(std::sqrt(2 * delta / 1.0)));
    CHECK(st.nu == 0.0);
  }
  SUBCASE("case 2: feasible, the boundary cuts the trust region") {
    VecD g(2), b(2);
    g << 1, 0;
    b << 0, 1;  // q 1, r 0, s 1; c = −0.1: B = 0.02 − 0.01 = 0.01 ≥ 0
    const auto [st, gb] = run(g, b, -0.1);
    CHECK(st.optim_case == 2);
    // A = q = 1, λ_a = √(A/B) = 10 clipped to [0, r/c] = [0, 0] → 0; λ_b = √(q/2δ) = √50 ≥ r/c = 0
    // f_a(0) = −½(1/1e-8) ≪ f_b(√50) → λ* = √50, ν* = max(0, λc − r)/s = 0 (λc < 0)
    CHECK(st.lambda == doctest::Approx(std::sqrt(50.0)));
    CHECK(st.nu == 0.0);
    CHECK(st.coef_x == doctest::Approx(1 / std::sqrt(50.0)));
    // the step is then the TRPO step: ½ΔᵀΔ = δ
    CHECK(0.5 * st.coef_x * st.coef_x * 1.0 == doctest::Approx(delta));
  }
  SUBCASE("case 1: infeasible but recoverable inside the trust region") {
    VecD g(2), b(2);
    g << 1, 0;
    b << 0, 1;  // c = 0.05 ≥ 0: B = 0.02 − 0.0025 = 0.0175 ≥ 0
    const double c = 0.05;
    const auto [st, gb] = run(g, b, c);
    CHECK(st.optim_case == 1);
    const double A = 1.0, B = 0.0175;
    const double la = std::sqrt(A / B);  // clipped to [r/c, ∞) = [0, ∞): unchanged
    const double lb = 0.0;               // √(q/2δ) clipped to [0, r/c] = [0, 0]
    const double fa = -0.5 * (A / la + B * la), fb = -0.5 * (1.0 / 1e-8 + 2 * delta * lb);
    CHECK(fa > fb);
    CHECK(st.lambda == doctest::Approx(la));
    CHECK(st.nu == doctest::Approx(la * c / 1.0));
    // Δ = (x − ν p)/λ = (g − ν b)/λ: the linearised cost c + bᵀΔ lands on 0
    const VecD step = st.coef_x * g + st.coef_p * b;
    CHECK(c + b.dot(step) == doctest::Approx(0.0).scale(1.0));
    CHECK(0.5 * step.dot(step) == doctest::Approx(delta).epsilon(1e-6));
  }
  SUBCASE("case 0: infeasible recovery → pure cost descent") {
    VecD g(2), b(2);
    g << 1, 0;
    b << 0, 0.1;  // s = 0.01, c = 1: B = 0.02 − 100 < 0
    const auto [st, gb] = run(g, b, 1.0);
    CHECK(st.optim_case == 0);
    CHECK(st.coef_x == 0.0);
    CHECK(st.coef_p == doctest::Approx(-std::sqrt(2 * delta / 0.01)));
  }
}

TEST_CASE("CPO runs end to end and logs its case") {
  Settings s = cpo_settings();
  s.set("steps=800", "cpo");
  s.set("steps_per_epoch=400", "cpo");
  s.set("update_iters=2", "cpo");
  Cpo<float> a(3, 1, s, 5);
  OnPolicyTrainer t("Pendulum-v1", a, s, 9);
  int rows = 0;
  t.run([&](const EpochRow& r) {
    ++rows;
    for (const auto& [k, v] : r.metrics) {
      CAPTURE(k);
      CHECK(std::isfinite(v));
      if (k == "Misc/OptimCase") CHECK(v == 1.0);  // Pendulum costs 0 and d = 0: c = 0, case 1
    }
  });
  CHECK(rows == 2);
}

TEST_CASE("CRPO steps on the reward while Ĵ_C ≤ d + 2 and on the cost beyond; RCPO's step has KL ≈ δ") {
  Fixture f;  // (for the batch)
  Settings s = crpo_settings();
  for (double jc : {0.0, 2.0, 2.5, 40.0}) {
    CAPTURE(jc);
    Crpo<double> c(3, 2, s, 4);
    Metrics m;
    c.update(f.b, jc, m);
    double rs = -1;
    for (int i = 0; i < m.n; ++i)
      if (std::string(m.names[i]) == "Misc/RewardStep") rs = m.values[i];
    CHECK(rs == (jc <= 2.0 ? 1.0 : 0.0));
  }
  Settings rs = rcpo_settings();
  Rcpo<double> r(3, 2, rs, 4);
  Metrics m;
  r.update(f.b, 1.0, m);
  double kl = -1, lam = -1;
  for (int i = 0; i < m.n; ++i) {
    if (std::string(m.names[i]) == "Train/KL") kl = m.values[i];
    if (std::string(m.names[i]) == "Metrics/LagrangeMultiplier") lam = m.values[i];
  }
  CHECK(lam == doctest::Approx(0.001 + 0.035).epsilon(1e-6));  // one Adam step up (Ĵ_C = 1 > 0)
  CHECK(kl > 0.3 * rs["target_kl"]);
  CHECK(kl < 1.5 * rs["target_kl"]);
}

TEST_CASE("RCPO and CRPO run end to end") {
  for (const char* id : {"rcpo", "crpo"}) {
    CAPTURE(id);
    Settings s = std::string(id) == "rcpo" ? rcpo_settings() : crpo_settings();
    s.set("steps=800", id);
    s.set("steps_per_epoch=400", id);
    std::unique_ptr<OnPolicyAlgorithm<float>> a;
    if (std::string(id) == "rcpo") a = std::make_unique<Rcpo<float>>(3, 1, s, 5);
    else a = std::make_unique<Crpo<float>>(3, 1, s, 5);
    OnPolicyTrainer t("Pendulum-v1", *a, s, 9);
    int rows = 0;
    t.run([&](const EpochRow& r) {
      ++rows;
      for (const auto& [k, v] : r.metrics) {
        CAPTURE(k);
        CHECK(std::isfinite(v));
      }
    });
    CHECK(rows == 2);
  }
}
