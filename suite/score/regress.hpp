// Cost/return regression of a campaign against a committed reference (per-seed scores).
// Both sides are normalised by one fixed yardstick, the reference's normaliser (PPO) means per
// env; per algorithm the aggregate (mean over envs) of the current campaign minus the
// reference's, with a stratified-bootstrap 95 % CI (seeds resampled within every (algorithm,
// env) cell of each side). A regression: the CI lies wholly below −tolerance for the return,
// or wholly above +tolerance for the cost. Per-env moves beyond both CIs are warnings.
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
};

struct RegressResult {
  std::vector<RegressLine> lines;
  std::vector<std::string> warnings;  // per-env moves, missing cells
  bool failed = false;
};

RegressResult regress(const std::vector<TrialScore>& current, const std::vector<TrialScore>& reference,
                      const std::string& normaliser, double tol_ret, double tol_cost, int bootstrap, uint64_t seed);

}  // namespace fdpi::suite
