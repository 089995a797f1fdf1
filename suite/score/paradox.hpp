// Statistics of the paradox comparison (`fdpi analyze paradox`): per-seed scores averaged
// over seeds, their spread, and the seed-to-seed noise of a difference of two means.
#pragma once
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "suite/campaign/store.hpp"

namespace fdpi::suite {

// the last-10 % mean of a progress column, NaN when the rows lack it
double tail_mean(const std::vector<EvalRecord>& rows, const std::string& column);

// one (env, algorithm) cell of the comparison: the seeds' scores and their means
struct ParadoxMean {
  int n = 0, n_viol = 0, n_gsd = 0;
  double ret = 0, cost = 0, viol = 0, gsd = 0;  // means over seeds
  double ret_sd = NAN, cost_sd = NAN;            // sample sd over seeds (n − 1); NAN with one seed
  std::vector<double> rets, costs;               // the per-seed scores
  std::vector<uint64_t> seeds;
  std::set<long> budgets;
};

double mean_of(const std::vector<double>& v);

// sample standard deviation (n − 1) of per-seed scores about their mean; NAN below two seeds
double seed_sd(const std::vector<double>& v, double mean);

// The seed-to-seed noise of a difference of two means (Welch's standard error,
// sqrt(sd_a²/n_a + sd_b²/n_b)), printed beside a "met": with a handful of seeds a mean
// difference inside 2 standard errors is not a finding (and with Welch–Satterthwaite's df of
// a few, the 5 % two-sided t is well above 2: 2.78 at df 4). NAN when a side has one seed.
struct Spread {
  double diff = NAN, se = NAN, z = NAN, df = NAN;
  std::string text() const;
};
// Welch's standard error and Welch–Satterthwaite df of mean_a − mean_b
Spread spread(double mean_a, double sd_a, int n_a, double mean_b, double sd_b, int n_b);

}  // namespace fdpi::suite
