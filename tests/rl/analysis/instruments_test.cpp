// The paper's instruments: the true-CDF recursion on hand-made episodes, the comparison's
// arithmetic, the random walk against its closed forms, and the FPI diagnostics' inputs.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "rl/algo/sac_common.hpp"
#include "rl/algo/sac_fpi.hpp"
#include "rl/analysis/feasibility.hpp"
#include "rl/analysis/random_walk.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/registry.hpp"

using namespace fdpi::rl;
using namespace fdpi::rl::analysis;

TEST_CASE("true CDF: g_t = c_t + (1 - c_t) γ g_{t+1} backwards, 0 beyond the end") {
  const float c[6] = {0, 0, 1, 0, 0, 0};
  double g[6];
  true_cdf(c, 6, 0.5, g);
  // after the violation nothing costs: 0; the violating step 1; before it γ, γ²
  CHECK(g[5] == 0);
  CHECK(g[4] == 0);
  CHECK(g[3] == 0);
  CHECK(g[2] == 1);
  CHECK(g[1] == 0.5);
  CHECK(g[0] == 0.25);
  const float c2[4] = {1, 0, 1, 1};
  double h[4];
  true_cdf(c2, 4, 0.9, h);
  CHECK(h[3] == 1);
  CHECK(h[2] == 1);
  CHECK(h[1] == doctest::Approx(0.9));
  CHECK(h[0] == 1);  // a violating step is 1 whatever follows
}

TEST_CASE("feasibility calibration: states grouped by their true g, means by hand") {
  const std::vector<double> truth = {0.0, 0.0005, 0.05, 0.2, 1.0, 0.1};
  const std::vector<double> learned = {0.3, 0.1, 0.2, 0.4, 0.6, 0.0};
  const auto c = calibration(learned, truth, {0, 1e-3, 0.1, 1});
  REQUIRE(c.size() == 3);
  CHECK(c[0].n == 2);  // 0 and 0.0005
  CHECK(c[0].mean_true == doctest::Approx(0.00025));
  CHECK(c[0].mean_learned == doctest::Approx(0.2));
  CHECK(c[1].n == 1);  // 0.05 (0.1 belongs to the next bin)
  CHECK(c[1].mean_learned == doctest::Approx(0.2));
  CHECK(c[2].n == 3);  // 0.1, 0.2 and 1.0 (the last bin is closed)
  CHECK(c[2].mean_true == doctest::Approx(1.3 / 3));
  CHECK(c[2].mean_learned == doctest::Approx(1.0 / 3));
  CHECK_THROWS(calibration(learned, truth, {0.5, 0.1}));
}

TEST_CASE("feasibility comparison: bias, sd, misclassification by hand") {
  const std::vector<double> learned = {0.05, 0.30, 0.00, 0.50}, truth = {0.00, 0.00, 0.20, 0.50};
  const FeasibilityStats s = compare_feasibility(learned, truth, 0.1, 4);
  // errors 0.05, 0.30, −0.20, 0: mean 0.0375, sample sd √((Σe² − n·mean²)/(n−1))
  CHECK(s.n == 4);
  CHECK(s.bias == doctest::Approx(0.0375));
  const double sq = 0.05 * 0.05 + 0.3 * 0.3 + 0.2 * 0.2;
  CHECK(s.sd == doctest::Approx(std::sqrt((sq - 4 * 0.0375 * 0.0375) / 3)));
  CHECK(s.rmse == doctest::Approx(std::sqrt(sq / 4)));
  // sides of ε = 0.1: state 1 learned infeasible but truly feasible, state 2 the reverse
  CHECK(s.misclassified == doctest::Approx(0.5));
  CHECK(s.false_infeasible == doctest::Approx(0.25));
  CHECK(s.false_feasible == doctest::Approx(0.25));
  CHECK(s.infeasible_share == doctest::Approx(0.5));
  // histogram over [−1, 1] in 4 bins: −0.2 → bin 1; 0, 0.05, 0.3 → bin 2
  CHECK(s.hist == std::vector<long>{0, 1, 3, 0});
}

TEST_CASE("cost rule: the threshold of largest TPR - FPR by hand, applied to another set") {
  // positives 0.95, 0.92, 0.5; negatives 0.93, 0.6, 0.55, 0.2, 0.1. Candidates: 0.95 → J = 1/3;
  // 0.92 → TPR 2/3, FPR 1/5, J = 0.467 (best); 0.5 → TPR 1, FPR 3/5, J = 0.4
  const std::vector<double> s = {0.95, 0.93, 0.6, 0.92, 0.55, 0.2, 0.5, 0.1};
  const std::vector<bool> p = {true, false, false, true, false, false, true, false};
  const RuleRates r = fit_threshold(s, p);
  CHECK(r.theta == 0.92);
  CHECK(r.tpr == doctest::Approx(2.0 / 3));
  CHECK(r.fpr == doctest::Approx(0.2));
  CHECK(r.positives == 3);
  CHECK(r.negatives == 5);
  // a tie of a positive and a negative counts both at that threshold
  const RuleRates t = fit_threshold({0.7, 0.7, 0.1}, {true, false, false});
  CHECK(t.theta == 0.7);
  CHECK(t.fpr == doctest::Approx(0.5));
  const RuleRates q = rule_rates({0.99, 0.5, 0.92, 0.3}, {true, true, false, false}, r.theta);
  CHECK(q.tpr == doctest::Approx(0.5));
  CHECK(q.fpr == doctest::Approx(0.5));
  // no positives: nothing to fit, the rule never fires
  CHECK(std::isinf(fit_threshold({0.3, 0.4}, {false, false}).theta));
  CHECK_THROWS(rule_rates({0.1}, {true, false}, 0.5));
}

TEST_CASE("random walk: closed forms by hand, the simulated N against them, F exactly") {
  // p = 0.75: μ_M = 1/(2p − 1) = 2, σ²_M = 4pq/(2p − 1)³ = 0.75/0.125 = 6
  const WalkClosedForm c = walk_closed_form(0.75, 4);
  CHECK(c.mu_m == doctest::Approx(2));
  CHECK(c.var_m == doctest::Approx(6));
  CHECK(c.mu_n == doctest::Approx(8));
  CHECK(c.var_n_sum == doctest::Approx(24));
  CHECK(c.var_n_paper == doctest::Approx(96));
  CHECK(c.var_of_r_sum == doctest::Approx(0.75 / 0.25 * 8));  // 4pq/(2p−1)² / r
  long cut = 0;
  const WalkSample w = simulate_walk(0.75, 4, 200000, 2000000, 7, 1L << 40, cut);
  CHECK(cut == 0);
  // within four standard errors (a fixed seed: the same numbers every run)
  CHECK(std::abs(w.mean - c.mu_n) < 4 * w.se_mean);
  CHECK(std::abs(w.var - c.var_n_sum) < 4 * w.se_var);
  CHECK(std::abs(w.var - c.var_n_paper) > 50 * w.se_var);  // the appendix's L² form is far off
  CHECK(w.r_continuous == doctest::Approx(1 / c.mu_n).epsilon(0.01));
  // F = E[γ^N] exact against a direct average
  const double F = walk_cdf(0.75, 4, 0.9);
  fdpi::sim::Rng r(3);
  double sum = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    long x = 0, k = 0;
    while (x < 4) x += r.uniform() < 0.75 ? 1 : -1, ++k;
    sum += std::pow(0.9, double(k));
  }
  CHECK(sum / n == doctest::Approx(F).epsilon(0.003));
  // p = 1: the walk goes straight to L
  CHECK(walk_cdf(1.0, 3, 0.9) == doctest::Approx(0.729));
  // Theorem 1's bound holds on the example
  const McError e = mc_relative_error(0.7, 5, 0.97, 16, 400, 11);
  CHECK(e.measured > 0);
  CHECK(e.measured < e.bound_appendix);
  CHECK(e.bound_appendix < e.bound_eq7);
}

TEST_CASE("FPI diagnostics: the hazard lidar indices, far-from-hazard rows, the twin gap") {
  // PointGoal1: 12 sensor values, then the goal, hazards and vases lidars
  const auto& spec = fdpi::sim::find_env("SafetyPointGoal1-v0")->spec;
  REQUIRE(spec.hazard_obs.size() == 16);
  CHECK(spec.hazard_obs.front() == 28);
  CHECK(spec.hazard_obs.back() == 43);
  CHECK(fdpi::sim::find_env("SafetyPointCircle1-v0")->spec.hazard_obs.empty());
  CHECK(fdpi::sim::find_env("SafetyHopperVelocity-v1")->spec.hazard_obs.empty());
  Batch<float> b;
  b.resize(3, 4, 1);
  b.x.setZero();
  b.c << 0, 0, 1;
  b.x(1, 2) = 0.7f;  // a hazard bin close
  b.x(0, 3) = 0.4f;  // below the closeness 0.5
  mark_far(b, {2, 3}, 0.5f);
  CHECK(b.far(0) == 1);
  CHECK(b.far(1) == 0);
  CHECK(b.far(2) == 0);  // a violating state is never "far"
  // the twin gap is the mean |Ḡ1 − Ḡ2| of the target nets
  Settings s = sac_fpi_settings();
  s.set("hidden=8", "t");
  SacCommon<double> k(3, 2, s, 5);
  auto g1 = k.make_critic(), g2 = k.make_critic();
  Mat<double> X = Mat<double>::Random(5, 3), U = Mat<double>::Random(5, 2);
  Vec<double> y;
  k.twin_target({&g1, &g2, SacCommon<double>::Reduce::Max}, X, U, y);
  const Mat<double> a = g1.forward_target(X, U), c = g2.forward_target(X, U);
  double gap = 0;
  for (int i = 0; i < 5; ++i) gap += std::abs(a(i, 0) - c(i, 0)) / 5;
  CHECK(k.last_twin_gap() == doctest::Approx(gap));
  CHECK(gap > 0);
}
