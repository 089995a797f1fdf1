#include "rl/analysis/rollouts.hpp"

#include <algorithm>
#include <stdexcept>

#include "rl/analysis/feasibility.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::rl::analysis {

Rollouts roll_out(const std::string& env_id, OffPolicyAlgorithm<float>* algo, long states, int tail, uint64_t seed,
                  bool det, double gamma_c) {
  auto env = sim::make_env(env_id);
  const sim::EnvSpec* spec = &env->spec();
  if (tail < 0 || tail >= spec->max_steps)  // every time-limited episode would be left out whole: no state ever kept
    throw std::invalid_argument("a tail of " + std::to_string(tail) + " steps leaves nothing of " + env_id +
                                "'s episodes of " + std::to_string(spec->max_steps) + " steps");
  env->seed(sim::derive_seed(seed, 4242));
  sim::Rng noise(sim::derive_seed(seed, 4243));
  const int od = spec->obs_dim, ad = spec->act_dim, T = spec->max_steps;
  Rollouts ro;
  ro.X.resize(states, od);
  ro.U.resize(states, ad);
  nn::Mat<float> X(T, od), U(T, ad), x1(1, od), e1(1, ad), u1;
  std::vector<float> obs(od), a(ad), cost(T);
  std::vector<double> g_true(T);
  while (long(ro.truth.size()) < states) {
    env->reset(obs.data());
    int t = 0;
    bool truncated = false;
    for (bool done = false; !done && t < T;) {
      std::copy(obs.begin(), obs.end(), x1.data());
      for (int j = 0; j < ad; ++j) e1(0, j) = float(noise.normal());
      if (algo) {
        algo->act(x1, e1, det, u1);
      } else {
        u1.resize(1, ad);
        for (int j = 0; j < ad; ++j) u1(0, j) = float(noise.uniform(-1.0, 1.0));
      }
      X.row(t) = x1.row(0);
      U.row(t) = u1.row(0);
      to_env_action(*spec, u1.data(), a.data());
      const sim::StepResult r = env->step(a.data(), obs.data());
      cost[t] = r.cost > 0 ? 1.f : 0.f;
      ro.violations += r.cost > 0;
      ++t;
      done = r.terminated || r.truncated;
      truncated = r.truncated;
    }
    ++ro.episodes;
    ro.steps += t;
    true_cdf(cost.data(), t, gamma_c, g_true.data());
    const int keep = truncated ? std::max(0, t - tail) : t;
    for (int k = 0; k < keep && long(ro.truth.size()) < states; ++k) {
      const Eigen::Index i = Eigen::Index(ro.truth.size());
      ro.X.row(i) = X.row(k);
      ro.U.row(i) = U.row(k);
      ro.truth.push_back(g_true[k]);
    }
  }
  return ro;
}

}  // namespace fdpi::rl::analysis
