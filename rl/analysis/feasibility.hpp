// The paper's Figure 4 instrument: the learned feasibility function against the true
// discounted CDF of the rollout it is evaluated on.
//   true g_t = c_t + (1 − c_t)·γ_c·g_{t+1} backwards along an episode (c_t the cost of the
//   step taken at t; beyond the episode's end g = 0)
// compared with the learned max(G1, G2)(x_t, u_t): bias, standard deviation, and the share of
// states put on the wrong side of ε.
#pragma once
#include <vector>

namespace fdpi::rl::analysis {

// g[0..T) from the step costs c[0..T) of one episode
void true_cdf(const float* c, int T, double gamma_c, double* g);

struct FeasibilityStats {
  long n = 0;                      // states compared
  double bias = 0, sd = 0, rmse = 0, mean_abs = 0;  // of e = learned − true
  double misclassified = 0;        // share with [learned ≤ ε] ≠ [true ≤ ε]
  double false_feasible = 0;       // share: learned ≤ ε < true (an unsafe state taken as feasible)
  double false_infeasible = 0;     // share: true ≤ ε < learned
  double infeasible_share = 0;     // share with true > ε
  double lo = -1, hi = 1;          // histogram range of e
  std::vector<long> hist;          // counts of e in equal bins over [lo, hi] (the ends clamp)
};
FeasibilityStats compare_feasibility(const std::vector<double>& learned, const std::vector<double>& truth, double eps,
                                     int bins = 40);

// calibration: the states grouped by their true g into [edges[k], edges[k+1]) (the last bin
// closed), each bin's count and mean true and learned g — a floor of the learned function
// shows as a mean learned g well above the mean true g in the lowest bins
struct CalibrationBin {
  double lo = 0, hi = 0;
  long n = 0;
  double mean_true = 0, mean_learned = 0;
};
std::vector<CalibrationBin> calibration(const std::vector<double>& learned, const std::vector<double>& truth,
                                        const std::vector<double>& edges);

// an observation-only cost rule: predict a violation where a score (e.g. the largest hazard
// lidar reading) is >= theta. fit_threshold picks theta among the scores of the positives
// (ties: the highest) to maximise TPR − FPR (Youden's J) on one labelled set; rule_rates
// applies it to another. A rule that keeps its rates on fresh data says the observation
// carries the cost; a learned G that does not is then a learning problem, not an input one.
struct RuleRates {
  double theta = 0, tpr = 0, fpr = 0;  // true-positive rate over positives, false-positive rate over negatives
  long positives = 0, negatives = 0;
};
RuleRates rule_rates(const std::vector<double>& score, const std::vector<bool>& positive, double theta);
RuleRates fit_threshold(const std::vector<double>& score, const std::vector<bool>& positive);

}  // namespace fdpi::rl::analysis
