// Cost/return regression of a campaign against a committed reference (per-seed scores).
// Both sides are normalised by one fixed yardstick, the reference's normaliser (PPO) means per
// env; per algorithm the aggregate (mean over envs) of the current campaign minus the
// reference's, with a stratified-bootstrap CI (seeds resampled within every (algorithm, env)
// cell of each side). A regression: the CI lies wholly below −tolerance for the return, or
// wholly above +tolerance for the cost. The CIs are family-wise 95 % (Bonferroni over the
// m = 2 × algorithms comparisons, each interval at 1 − 0.05/m), so that the unchanged code on
// other seeds raises a false alarm with at most about 5 % probability however many algorithms
// the campaign has. Per-env moves beyond both per-cell CIs are warnings.
#pragma once
#include <string>
#include <vector>

#include "suite/score/score.hpp"

namespace fdpi::suite {

struct RegressLine {
  std::string algo;
  double ref_ret = 0, cur_ret = 0, d_ret = 0, d_ret_lo = 0, d_ret_hi = 0;
  double ref_cost = 0, cur_cost = 0, d_cost = 0, d_cost_lo = 0, d_cost_hi = 0;
  bool ret_drop = false, cost_rise = false;
  // the gate's power: the smallest shift of the normalised mean (return down, cost up) that it
  // flags with probability >= 80 % at its family-wise false-alarm rate, from the reference's
  // per-seed spread, both sides with the reference's seeds per cell: tolerance + (z_{1-tail} +
  // z_{0.8}) * sqrt(2) * se, se the standard error of the reference's normalised mean (NaN
  // with one seed in a cell)
  double mde_ret = 0, mde_cost = 0;
};

struct RegressResult {
  std::vector<RegressLine> lines;
  std::vector<std::string> warnings;  // per-env moves, missing cells
  std::vector<std::string> missing;   // "algo on env": reference cells the campaign has no finished trial of
  bool failed = false;
  int comparisons = 0;  // m: return and cost per algorithm
  double level = 0;     // each interval's coverage, 1 − 0.05/m
};

// the standard normal quantile Phi^{-1}(p), 0 < p < 1
double normal_quantile(double p);

RegressResult regress(const std::vector<TrialScore>& current, const std::vector<TrialScore>& reference,
                      const std::string& normaliser, double tol_ret, double tol_cost, int bootstrap, uint64_t seed);

}  // namespace fdpi::suite
