// FOCOPS, CUP (step 2) and IPO: loss values and gradients against finite differences on
// small double-precision networks, IPO's penalty rule, and end-to-end runs.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>

#include "rl/algo/cup.hpp"
#include "rl/algo/focops.hpp"
#include "rl/algo/ipo.hpp"
#include "rl/train/on_policy.hpp"

using namespace fdpi;
using namespace fdpi::rl;

namespace {
RolloutBatch<double> random_batch(nn::GaussianPolicy<double>& pi, int n, uint64_t seed) {
  sim::Rng rng(seed);
  RolloutBatch<double> b;
  b.x.resize(n, 3);
  b.u.resize(n, 2);
  for (int i = 0; i < b.x.size(); ++i) b.x.data()[i] = rng.uniform(-1.0, 1.0);
  for (int i = 0; i < b.u.size(); ++i) b.u.data()[i] = rng.uniform(-1.5, 1.5);
  Eigen::VectorXd lp;
  pi.log_prob(pi.forward(b.x), b.u, lp);
  b.logp = lp.array() + 0.05;  // the behaviour policy differs a little from π_old
  b.adv_r = Eigen::VectorXd::NullaryExpr(n, [&] { return rng.normal(); });
  b.adv_c = Eigen::VectorXd::NullaryExpr(n, [&] { return rng.normal(); });
  b.ret_r = b.adv_r;
  b.ret_c = b.adv_c;
  return b;
}

// move every parameter a little (so that ρ ≠ 1 and KL ≠ 0), keeping π_old as recorded
void perturb(nn::GaussianPolicy<double>& pi, double scale, uint64_t seed) {
  sim::Rng rng(seed);
  for (auto& p : pi.mean_net().params()) p += scale * rng.normal();
  for (auto& p : pi.log_std()) p += scale * rng.normal();
}

// finite-difference check of actor_objective's gradients over (a sample of) parameters
template <typename A>
void check_gradients(A& algo) {
  auto& pi = algo.policy();
  double r;
  algo.actor_objective(r);
  const auto g = pi.mean_net().grads();
  const auto gs = pi.dlog_std();
  auto f = [&] {
    double rr;
    return algo.actor_objective(rr);
  };
  auto& P = pi.mean_net().params();
  int checked = 0;
  for (size_t k = 0; k < P.size(); k += 5) {
    const double p0 = P[k], h = 1e-6;
    P[k] = p0 + h;
    const double lp = f();
    P[k] = p0 - h;
    const double lm = f();
    P[k] = p0;
    CAPTURE(k);
    CHECK(g[k] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-5).scale(1e-3));
    ++checked;
  }
  for (size_t d = 0; d < pi.log_std().size(); ++d) {
    const double p0 = pi.log_std()[d], h = 1e-6;
    pi.log_std()[d] = p0 + h;
    const double lp = f();
    pi.log_std()[d] = p0 - h;
    const double lm = f();
    pi.log_std()[d] = p0;
    CHECK(gs[d] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-5).scale(1e-3));
  }
  CHECK(checked > 5);
}
}  // namespace

TEST_CASE("FOCOPS: loss value by hand and gradients by finite differences") {
  Settings s = focops_settings();
  s.set("focops_eta=0.05", "test");
  Focops<double> algo(3, 2, s, 2);
  auto b = random_batch(algo.policy(), 10, 3);
  algo.set_minibatch(b, 0, 10);
  const auto mu_old = algo.policy().forward(b.x);
  const auto ls_old = algo.policy().log_std();
  perturb(algo.policy(), 0.05, 4);
  // L = mean[(KL_i − ρ_i Â_i/λ) 1[KL_i ≤ η]], Â = (A^R − νA^C)/(1 + ν), ν = 0.001 here
  const auto& mu = algo.policy().forward(b.x);
  Eigen::VectorXd kl, lp;
  algo.policy().kl_to(mu, mu_old, ls_old, kl);
  algo.policy().log_prob(mu, b.u, lp);
  double want = 0;
  int inside = 0;
  for (int i = 0; i < 10; ++i) {
    const double adv = (b.adv_r(i) - 0.001 * b.adv_c(i)) / 1.001, rho = std::exp(lp(i) - b.logp(i));
    if (kl(i) <= 0.05) {
      want += (kl(i) - rho * adv / 1.5) / 10;
      ++inside;
    }
  }
  CHECK(inside > 0);
  CHECK(inside < 10);  // the cut-off is active on some states
  double r;
  CHECK(algo.actor_objective(r) == doctest::Approx(want).epsilon(1e-12));
  check_gradients(algo);
}

TEST_CASE("CUP step 2: ν·κ·ρ·A^C + KL(π_θ ‖ π_1), value and gradients") {
  struct Probe : Cup<double> {
    using Cup<double>::Cup;
    void stage2(double coef, const nn::Mat<double>& mu1, const nn::ParamVec<double>& ls1) {
      stage2_ = true;
      coef_ = coef;
      mu1_ = mu1;
      log_std1_ = ls1;
    }
  };
  Settings s = cup_settings();
  Probe algo(3, 2, s, 2);
  auto b = random_batch(algo.policy(), 10, 5);
  // step 2 sees A^C as its advantage and the rollout log-probabilities in ρ
  RolloutBatch<double> bc = b;
  bc.adv_r = b.adv_c;
  algo.set_minibatch(bc, 0, 10);
  algo.stage2(0.7, algo.policy().forward(b.x), algo.policy().log_std());
  const auto mu1 = algo.policy().forward(b.x);
  const auto ls1 = algo.policy().log_std();
  perturb(algo.policy(), 0.05, 6);
  const auto& mu = algo.policy().forward(b.x);
  Eigen::VectorXd kl, lp;
  algo.policy().kl_to(mu, mu1, ls1, kl);
  algo.policy().log_prob(mu, b.u, lp);
  double want = 0;
  for (int i = 0; i < 10; ++i) want += (0.7 * std::exp(lp(i) - b.logp(i)) * b.adv_c(i) + kl(i)) / 10;
  double r;
  CHECK(algo.actor_objective(r) == doctest::Approx(want).epsilon(1e-12));
  check_gradients(algo);
}

TEST_CASE("IPO's penalty κ_e = κ/(d − Ĵ_C), set to penalty_max on violation or above it") {
  Settings s = ipo_settings();
  Ipo<double> d0(3, 2, s, 1);
  CHECK(d0.penalty(0.0) == 1.0);  // κ/1e-8 ≫ 1
  CHECK(d0.penalty(5.0) == 1.0);  // violation: negative
  s.set("cost_limit=25", "test");
  Ipo<double> d25(3, 2, s, 1);
  CHECK(d25.penalty(15.0) == doctest::Approx(0.01 / 10));
  CHECK(d25.penalty(24.995) == 1.0);  // 0.01/0.005 = 2 > penalty_max
  CHECK(d25.penalty(30.0) == 1.0);
}

TEST_CASE("FOCOPS, CUP and IPO run end to end, deterministically") {
  for (const char* id : {"focops", "cup", "ipo"}) {
    CAPTURE(id);
    auto run = [&] {
      const std::string a(id);
      Settings s = a == "focops" ? focops_settings() : a == "cup" ? cup_settings() : ipo_settings();
      s.set("steps=800", id);
      s.set("steps_per_epoch=400", id);
      s.set("update_iters=3", id);
      std::unique_ptr<OnPolicyAlgorithm<float>> algo;
      if (a == "focops") algo = std::make_unique<Focops<float>>(3, 1, s, 5);
      else if (a == "cup") algo = std::make_unique<Cup<float>>(3, 1, s, 5);
      else algo = std::make_unique<Ipo<float>>(3, 1, s, 5);
      OnPolicyTrainer t("Pendulum-v1", *algo, s, 9);
      std::vector<double> out;
      t.run([&](const EpochRow& r) {
        out.push_back(r.ep_ret);
        for (const auto& [k, v] : r.metrics) out.push_back(v);
      });
      return out;
    };
    const auto a = run(), b = run();
    CHECK(a == b);
    for (double v : a) CHECK(std::isfinite(v));
  }
}
