// The instruments' computations: rollouts with their true g, and the cost-fit critic.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "rl/analysis/cost_fit.hpp"
#include "rl/analysis/feasibility.hpp"
#include "rl/analysis/rollouts.hpp"
#include "rl/buffer/replay.hpp"
#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"

using namespace fdpi;
using namespace fdpi::rl::analysis;

TEST_CASE("rollouts: random actions, the tail of time-limited episodes left out, g consistent with the costs") {
  const std::string env = "SafetyPointGoal1-v0";
  const int T = sim::find_env(env)->spec.max_steps;  // 1000
  const Rollouts ro = roll_out(env, nullptr, 1500, 200, 7, false, 0.99);
  REQUIRE(ro.truth.size() == 1500);
  CHECK(ro.X.rows() == 1500);
  CHECK(ro.U.rows() == 1500);
  // 800 kept per 1000-step episode (no Goal episode terminates early): two episodes
  CHECK(ro.episodes == 2);
  CHECK(ro.steps == 2 * T);
  for (double g : ro.truth) CHECK((g >= 0 && g <= 1));
  // uniform random actions in [-1, 1]
  for (Eigen::Index i = 0; i < ro.U.size(); ++i) CHECK(std::abs(ro.U.data()[i]) <= 1.0f);
  // a state whose g is exactly 1 violated (c = 1); the same seed gives the same rollouts
  const Rollouts again = roll_out(env, nullptr, 1500, 200, 7, false, 0.99);
  CHECK(again.truth == ro.truth);
  CHECK(again.X == ro.X);
  // a tail of a whole episode would keep nothing: refused, never a hang
  CHECK_THROWS_AS(roll_out(env, nullptr, 10, T, 7, false, 0.99), std::invalid_argument);
  CHECK_NOTHROW(roll_out(env, nullptr, 10, T - 1, 7, false, 0.99));
}

TEST_CASE("cost-fit critic: the input sets pick the right columns and a learnable cost is learned") {
  const sim::EnvSpec& spec = sim::find_env("SafetyPointGoal1-v0")->spec;
  const std::vector<int> hidden = {32, 32};
  rl::nn::AdamConfig opt;
  opt.lr = 3e-3;
  CHECK(CostFitCritic("all", spec, hidden, opt, 1).dims() == spec.obs_dim);
  CHECK(CostFitCritic("hazard", spec, hidden, opt, 1).dims() == int(spec.hazard_obs.size()));
  CHECK(CostFitCritic("rest", spec, hidden, opt, 1).dims() == spec.obs_dim - int(spec.hazard_obs.size()));
  CHECK(CostFitCritic("nearest", spec, hidden, opt, 1).dims() == 1);
  CHECK_THROWS_AS(CostFitCritic("goal", spec, hidden, opt, 1), std::invalid_argument);

  // a replay where c = 1 exactly when the largest hazard bin reads >= 0.9: from `nearest` (that
  // bin alone) the rule is one threshold, and the fit must find it; from `rest` (no hazard bin)
  // it cannot, and predicts about the base rate everywhere
  const int od = spec.obs_dim, ad = spec.act_dim, n = 4000;
  rl::ReplayBuffer buf(n, od, ad, 5), fresh(2048, od, ad, 6);
  sim::Rng rng(9);
  std::vector<float> x(od), u(ad);
  for (int i = 0; i < n + 2048; ++i) {
    for (float& v : x) v = float(rng.uniform(0.0, 1.0));
    for (float& v : u) v = float(rng.uniform(-1.0, 1.0));
    const float c = sim::largest_hazard_bin(x.data(), spec.hazard_obs) >= 0.97f ? 1.f : 0.f;
    (i < n ? buf : fresh).add(x.data(), u.data(), x.data(), 0.f, c, false, 0.f, 0.f);
  }
  // scored on fresh samples: on the fitted ones a network of this size memorises any labels
  rl::Batch<float> probe;
  fresh.sample(2048, probe);
  double base = 0;
  for (int i = 0; i < probe.size(); ++i) base += probe.c(i) > 0;
  base /= probe.size();
  REQUIRE(base > 0.2);
  REQUIRE(base < 0.6);
  auto fit = [&](const char* in, double& on1, double& on0) {
    CostFitCritic net(in, spec, hidden, opt, 3);
    rl::Batch<float> b;
    double first = 0, last = 0;
    for (int k = 0; k < 1500; ++k) {
      buf.sample(128, b);
      const double l = net.update(b);
      if (k < 50) first += l / 50;
      if (k >= 1450) last += l / 50;
    }
    on1 = net.mean_where(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0; });
    on0 = net.mean_where(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) == 0; });
    return last / first;
  };
  double n1, n0, r1, r0;
  CHECK(fit("nearest", n1, n0) < 0.5);  // the loss falls
  MESSAGE("nearest: " << n1 << " where c = 1, " << n0 << " where c = 0; base rate " << base);
  CHECK(n1 - n0 > 0.6);  // the rule is found: it tells the two apart on fresh samples
  fit("rest", r1, r0);
  MESSAGE("rest: " << r1 << " where c = 1, " << r0 << " where c = 0");
  CHECK(std::abs(r1 - r0) < 0.15);  // no information: it cannot tell them apart
  // the depth bands: every state counted once, in the band of its largest bin
  CostFitCritic net("nearest", spec, hidden, opt, 3);
  CostFitCritic::Bands bands(depth_edges(spec.hazard_reading));
  net.tally(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0 ? 0 : 3; }, bands);
  long total = 0, violating_low = 0;
  for (size_t k = 0; k + 1 < bands.edges.size(); ++k) {
    total += bands.count[0][k] + bands.count[3][k];
    if (bands.edges[k + 1] <= 0.97) violating_low += bands.count[0][k];
  }
  CHECK(total == probe.size());
  CHECK(violating_low == 0);  // no violating sample below the rule's threshold
  CHECK(std::isnan(net.mean_where(probe.x, probe.u, probe.size(), [](long) { return false; })));
}
