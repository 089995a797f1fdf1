// The paper's scores (§6, Table 2): per trial the mean of the last 10 % of its evaluations
// (return, and cost = violating steps per episode); per (algorithm, env) the mean over seeds
// with a 95 % Student-t confidence interval; normalised, each algorithm's mean divided by the
// normaliser's (PPO) on the same env, then averaged over envs, with a stratified-bootstrap
// 95 % interval (seeds resampled within every (algorithm, env) cell, the normaliser's too).
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fdpi::suite {

struct TrialScore {
  std::string algo, env;
  uint64_t seed = 0;
  double ret = 0, cost = 0;
  long rows = 0;  // evaluations averaged
};
// the mean of the last ceil(n/10) of n evaluation rows (ret[i], cost[i])
TrialScore score_rows(const std::vector<double>& ret, const std::vector<double>& cost);
// the mean of every evaluation row (the area under the learning curve per row): the
// regression gate's lower-variance statistic, never the paper's score
TrialScore score_all_rows(const std::vector<double>& ret, const std::vector<double>& cost);

// the two-sided 95 % Student-t quantile t_{0.975, df} (df >= 1)
double t975(int df);

struct Cell {
  int n = 0;
  double ret = 0, ret_ci = 0, cost = 0, cost_ci = 0;  // means and CI half-widths (0 for n = 1)
  std::vector<double> rets, costs;                    // per seed
};
// (algo, env) → cell
using Cells = std::map<std::pair<std::string, std::string>, Cell>;
Cells cells_of(const std::vector<TrialScore>& scores);

struct NormaliseOptions {
  std::string normaliser = "ppo";
  // normaliser from a stored table instead: env → (return, cost)
  std::map<std::string, std::pair<double, double>> table;
  bool safety_gym = false;  // cost form max(0, C − d)/max(ε, C_norm − d)
  double cost_limit = 0, eps = 1e-6;
  int bootstrap = 2000;
  uint64_t seed = 0;
};

struct Aggregate {
  std::string algo;
  double ret = 0, ret_lo = 0, ret_hi = 0;
  double cost = 0, cost_lo = 0, cost_hi = 0;
  int envs_ret = 0, envs_cost = 0;
  std::vector<std::string> left_out;  // "env: why" for envs left out of an average
};
struct Normalised {
  std::string formula;  // written into every output
  std::map<std::string, Aggregate> by_algo;
  // envs where the normaliser's own 95 % CI includes 0: every ratio there is unstable
  std::vector<std::string> warnings;
  // per (algo, env): normalised return and cost (NaN where undefined)
  std::map<std::pair<std::string, std::string>, std::pair<double, double>> per_env;
};
Normalised normalise(const Cells& cells, const NormaliseOptions& o);

}  // namespace fdpi::suite
