// Rollouts for the instruments: states visited by a learner's policy (or by uniform random
// actions) on a fresh env, each with its true discounted CDF g (feasibility.hpp's true_cdf)
// and the action taken there. The last `tail` steps of a time-limited episode are left out:
// what follows the time limit is unknown, so their g is too.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/nn/mlp.hpp"

namespace fdpi::rl::analysis {

struct Rollouts {
  nn::Mat<float> X, U;         // the kept states and the actions taken there
  std::vector<double> truth;   // their true g
  long steps = 0, violations = 0, episodes = 0;
};

// `states` states of fresh episodes of `algo` on env_id (nullptr: uniform random actions in
// [−1, 1]); `det` acts with the policy's mean. std::invalid_argument when tail would leave
// nothing of a time-limited episode (tail >= its length).
Rollouts roll_out(const std::string& env_id, OffPolicyAlgorithm<float>* algo, long states, int tail, uint64_t seed,
                  bool det, double gamma_c);

// a feasibility function evaluated at every rollout state, in chunks of 1000
template <typename F>
std::vector<double> learned_at(const Rollouts& ro, F&& feasibility) {
  std::vector<double> out(ro.truth.size());
  Eigen::VectorXf g;
  for (Eigen::Index i = 0; i < Eigen::Index(out.size()); i += 1000) {
    const Eigen::Index n = std::min<Eigen::Index>(1000, Eigen::Index(out.size()) - i);
    feasibility(nn::Mat<float>(ro.X.middleRows(i, n)), nn::Mat<float>(ro.U.middleRows(i, n)), g);
    for (Eigen::Index k = 0; k < n; ++k) out[size_t(i + k)] = double(g(k));
  }
  return out;
}

}  // namespace fdpi::rl::analysis
