// Cost/return regression of a campaign against a committed reference (per-seed scores).
// Both sides are normalised by one fixed yardstick, the reference's normaliser (PPO) means per
// env; per algorithm the aggregate (mean over envs) of the current campaign minus the
// reference's. Each algorithm gets two tests, each one-sided (sides "worse", the default: the
// return fell by more than the return tolerance, the cost rose by more than the cost tolerance)
// or two-sided (sides "both": it moved beyond its tolerance in either direction). A two-sided
// return test sees a learner that stops honouring its constraint, which shows first as a return
// that rises (as with a feasibility test that passes every state); a move in the better
// direction is reported as a change, not a regression. The test is Student's t on
// the aggregate's difference: paired by seed when every seed of the campaign is one of the
// reference's, at least 2 in every env of the algorithm (the same seed gives both sides the same
// initial networks, warm-up data and evaluation layouts, so their share of the spread cancels;
// the reference side is then its values on those seeds), else Welch's with the
// Welch-Satterthwaite degrees of freedom. The m = 2 x algorithms p-values are held to a
// family-wise false-alarm rate alpha (5 %) by Holm's step-down. Per-env moves beyond both
// per-cell CIs are warnings.
#pragma once
#include <limits>
#include <string>
#include <vector>

#include "suite/score/score.hpp"

namespace fdpi::suite {

struct RegressOptions {
  std::string normaliser = "ppo";
  double tol_ret = 0, tol_cost = 0;  // normalised units
  double alpha = 0.05;               // family-wise false-alarm rate
  bool two_sided_ret = false;        // sides "both" for the return: a move either way is flagged
  bool two_sided_cost = false;       // and for the cost
};

// one comparison: a return drop or a cost rise (one-sided), or a move of either (two-sided)
struct RegressTest {
  double ref = 0, cur = 0, diff = 0;  // normalised aggregates, cur - ref
  double se = 0, df = 0;              // standard error of diff and its degrees of freedom (NaN: untestable)
  double lo = 0, hi = 0;              // diff -/+ t_{1-alpha/m, df} se (alpha/2m two-sided): Holm's first step's bound
  double p = 1;                       // p-value of (shift beyond the tolerance): one-sided, or two-sided
  bool worse = true;                  // the direction tested (two-sided: the one the shift points to)
  bool paired = false;
  bool point = false;    // a cell with one seed: no spread, the difference against the tolerance alone
  bool flagged = false;  // Holm rejects "no regression"
  // the gate's power: the smallest shift of the normalised mean (return down, cost up) that it
  // flags with probability >= 80 % when it is the only one, i.e. at Holm's first level alpha/m:
  // tolerance + (t_{1-alpha/m} + t_{0.8}) se0 (two-sided: t_{1-alpha/2m}), se0 from the reference's per-seed spread with the
  // campaign's seeds per cell (the reference's when it is recorded), unpaired (pairing can only
  // narrow it); NaN with one seed in a cell
  double mde = 0;
  // the same for the paired test, from the reference's replicate (the same seeds run again on
  // another numeric platform): se0 from the spread of the replicate-minus-reference differences
  // per seed with this campaign's seeds per cell; NaN without a replicate, with fewer than 2 of
  // its seeds in a cell, or where it holds the reference's bits on every seed (no spread
  // measured: the unpaired figure stands). It is the power of the test CI makes (paired, against any change that
  // decorrelates the trials as much as a change of platform does)
  double mde_paired = std::numeric_limits<double>::quiet_NaN();
};

struct RegressLine {
  std::string algo;
  RegressTest ret, cost;
  int seeds = 0, ref_seeds = 0;  // trials compared, summed over the envs: this campaign's, the reference's
};

struct RegressResult {
  std::vector<RegressLine> lines;
  std::vector<std::string> warnings;  // per-env moves, missing cells, untestable comparisons
  std::vector<std::string> missing;   // "algo on env": reference cells the campaign has no finished trial of
  bool failed = false;     // some comparison flagged
  bool regressed = false;  // some comparison flagged in the worse direction
  int comparisons = 0;  // m: return and cost per algorithm of the reference (the family)
  double level = 0;     // Holm's first level, alpha / m
};

// the standard normal quantile Phi^{-1}(p), 0 < p < 1
double normal_quantile(double p);
// Student's t: quantile and upper tail P(T > t) with df > 0 degrees of freedom (df = inf: normal)
double t_quantile(double p, double df);
double t_upper(double t, double df);

// Holm's step-down at family-wise level alpha: which of the p-values are rejected
std::vector<bool> holm(const std::vector<double>& p, double alpha);

// replicate: the reference's seeds run again on another numeric platform (may be empty); it only
// feeds mde_paired
RegressResult regress(const std::vector<TrialScore>& current, const std::vector<TrialScore>& reference,
                      const RegressOptions& o, const std::vector<TrialScore>& replicate = {});

}  // namespace fdpi::suite
