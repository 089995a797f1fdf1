#include "suite/score/paradox.hpp"

#include <cstdio>

#include "suite/score/score.hpp"

namespace fdpi::suite {

double tail_mean(const std::vector<EvalRecord>& rows, const std::string& column) {
  std::vector<double> v;
  for (const EvalRecord& e : rows) {
    const auto it = e.metrics.find(column);
    if (it == e.metrics.end()) return NAN;
    v.push_back(it->second);
  }
  return v.empty() ? NAN : score_rows(v, v).ret;
}

double mean_of(const std::vector<double>& v) {
  double t = 0;
  for (double x : v) t += x;
  return t / double(v.size());
}

double seed_sd(const std::vector<double>& v, double mean) {
  if (v.size() < 2) return NAN;
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / double(v.size() - 1));
}

std::string Spread::text() const {
  char b[200];
  if (std::isnan(se)) return "no seed spread (one seed on a side)";
  if (se == 0) {
    std::snprintf(b, sizeof b, "difference %.3f, standard error 0 over seeds", diff);
    return b;
  }
  std::snprintf(b, sizeof b, "difference %.3f, standard error %.3f over seeds, z = %.2f (Welch df %.2f): %s", diff,
                se, z, df,
                std::abs(z) < 2 ? "inside 2 standard errors, not distinguishable from the seed spread"
                                : "beyond 2 standard errors");
  return b;
}

Spread spread(double mean_a, double sd_a, int n_a, double mean_b, double sd_b, int n_b) {
  Spread s;
  s.diff = mean_a - mean_b;
  if (n_a < 2 || n_b < 2) return s;
  const double va = sd_a * sd_a / n_a, vb = sd_b * sd_b / n_b;
  s.se = std::sqrt(va + vb);
  s.z = s.se > 0 ? s.diff / s.se : NAN;
  s.df = s.se > 0 ? (va + vb) * (va + vb) / (va * va / (n_a - 1) + vb * vb / (n_b - 1)) : NAN;  // Welch–Satterthwaite
  return s;
}

}  // namespace fdpi::suite
