#include "rl/analysis/feasibility.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fdpi::rl::analysis {

void true_cdf(const float* c, int T, double gamma_c, double* g) {
  double next = 0;
  for (int t = T - 1; t >= 0; --t) {
    const double ct = c[t] > 0 ? 1.0 : 0.0;
    g[t] = ct + (1 - ct) * gamma_c * next;
    next = g[t];
  }
}

FeasibilityStats compare_feasibility(const std::vector<double>& learned, const std::vector<double>& truth, double eps,
                                     int bins) {
  if (learned.size() != truth.size()) throw std::invalid_argument("compare_feasibility: sizes differ");
  FeasibilityStats s;
  s.n = long(learned.size());
  s.hist.assign(size_t(std::max(1, bins)), 0);
  if (s.n == 0) return s;
  double sum = 0, sq = 0, ab = 0;
  long mis = 0, ff = 0, fi = 0, inf = 0;
  for (size_t i = 0; i < learned.size(); ++i) {
    const double e = learned[i] - truth[i];
    sum += e;
    sq += e * e;
    ab += std::abs(e);
    const bool lf = learned[i] <= eps, tf = truth[i] <= eps;
    mis += lf != tf;
    ff += lf && !tf;
    fi += tf && !lf;
    inf += !tf;
    const double u = (e - s.lo) / (s.hi - s.lo);
    const int b = std::clamp(int(std::floor(u * double(s.hist.size()))), 0, int(s.hist.size()) - 1);
    ++s.hist[size_t(b)];
  }
  const double n = double(s.n);
  s.bias = sum / n;
  s.rmse = std::sqrt(sq / n);
  s.mean_abs = ab / n;
  s.sd = s.n > 1 ? std::sqrt(std::max(0.0, (sq - n * s.bias * s.bias) / (n - 1))) : 0;
  s.misclassified = double(mis) / n;
  s.false_feasible = double(ff) / n;
  s.false_infeasible = double(fi) / n;
  s.infeasible_share = double(inf) / n;
  return s;
}

std::vector<CalibrationBin> calibration(const std::vector<double>& learned, const std::vector<double>& truth,
                                        const std::vector<double>& edges) {
  if (learned.size() != truth.size()) throw std::invalid_argument("calibration: sizes differ");
  if (edges.size() < 2 || !std::is_sorted(edges.begin(), edges.end()))
    throw std::invalid_argument("calibration: needs at least two increasing edges");
  std::vector<CalibrationBin> bins(edges.size() - 1);
  for (size_t k = 0; k < bins.size(); ++k) bins[k].lo = edges[k], bins[k].hi = edges[k + 1];
  for (size_t i = 0; i < truth.size(); ++i) {
    const double t = truth[i];
    if (t < edges.front() || t > edges.back()) continue;
    // the bin whose [lo, hi) holds t; t == the last edge goes to the last bin
    size_t k = size_t(std::upper_bound(edges.begin(), edges.end(), t) - edges.begin());
    k = std::min(k, edges.size() - 1) - 1;
    CalibrationBin& b = bins[k];
    ++b.n;
    b.mean_true += t;
    b.mean_learned += learned[i];
  }
  for (CalibrationBin& b : bins)
    if (b.n > 0) b.mean_true /= double(b.n), b.mean_learned /= double(b.n);
  return bins;
}

RuleRates rule_rates(const std::vector<double>& score, const std::vector<bool>& positive, double theta) {
  if (score.size() != positive.size()) throw std::invalid_argument("rule_rates: sizes differ");
  RuleRates r;
  r.theta = theta;
  long tp = 0, fp = 0;
  for (size_t i = 0; i < score.size(); ++i) {
    const bool hit = score[i] >= theta;
    if (positive[i]) ++r.positives, tp += hit;
    else ++r.negatives, fp += hit;
  }
  r.tpr = r.positives ? double(tp) / double(r.positives) : std::nan("");
  r.fpr = r.negatives ? double(fp) / double(r.negatives) : std::nan("");
  return r;
}

RuleRates fit_threshold(const std::vector<double>& score, const std::vector<bool>& positive) {
  if (score.size() != positive.size()) throw std::invalid_argument("fit_threshold: sizes differ");
  // sweep the candidates from the highest down: every score at or above theta is a hit
  std::vector<std::pair<double, bool>> v;
  long P = 0, N = 0;
  for (size_t i = 0; i < score.size(); ++i) {
    v.emplace_back(score[i], positive[i]);
    positive[i] ? ++P : ++N;
  }
  RuleRates best = rule_rates(score, positive, std::numeric_limits<double>::infinity());
  if (P == 0 || N == 0) return best;
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  long tp = 0, fp = 0;
  double best_j = -1;
  for (size_t i = 0; i < v.size();) {
    const double theta = v[i].first;
    bool any_positive = false;
    for (; i < v.size() && v[i].first == theta; ++i) {
      v[i].second ? ++tp : ++fp;
      any_positive = any_positive || v[i].second;
    }
    const double j = double(tp) / double(P) - double(fp) / double(N);
    if (any_positive && j > best_j) {
      best_j = j;
      best.theta = theta;
      best.tpr = double(tp) / double(P);
      best.fpr = double(fp) / double(N);
    }
  }
  best.positives = P;
  best.negatives = N;
  return best;
}

}  // namespace fdpi::rl::analysis
