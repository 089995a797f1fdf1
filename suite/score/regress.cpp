#include "suite/score/regress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "sim/core/rng.hpp"

namespace fdpi::suite {
namespace {

double pct(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const size_t i = size_t(pos);
  const double f = pos - double(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

double sample_var(const std::vector<double>& v) {
  if (v.size() < 2) return std::nan("");
  double m = 0, ss = 0;
  for (double x : v) m += x / double(v.size());
  for (double x : v) ss += (x - m) * (x - m);
  return ss / double(v.size() - 1);
}

}  // namespace

double normal_quantile(double p) {
  // bisection on Phi(z) = erfc(-z / sqrt 2) / 2, monotone; 200 halvings of [-40, 40] reach the
  // double's resolution
  double lo = -40, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

RegressResult regress(const std::vector<TrialScore>& current, const std::vector<TrialScore>& reference,
                      const std::string& normaliser, double tol_ret, double tol_cost, int bootstrap, uint64_t seed) {
  RegressResult out;
  const Cells cur = cells_of(current), ref = cells_of(reference);
  // the yardstick: the reference normaliser's means per env
  std::map<std::string, std::pair<double, double>> yard;
  for (const auto& [k, c] : ref)
    if (k.first == normaliser) yard[k.second] = {c.ret, c.cost};
  std::set<std::string> algos;
  for (const auto& [k, c] : ref) algos.insert(k.first);
  // Bonferroni: m = 2 comparisons (return, cost) per algorithm, each interval at 1 − 0.05/m, so
  // that all of them hold together with 95 % probability (a family-wise false alarm ≤ 5 %)
  out.comparisons = 2 * int(algos.size());
  const double tail = 0.025 / double(std::max(1, out.comparisons));
  out.level = 1 - 2 * tail;
  sim::Rng rng(seed);
  for (const std::string& algo : algos) {
    // the envs both sides hold for this algorithm
    std::vector<std::string> envs;
    for (const auto& [k, c] : ref) {
      if (k.first != algo) continue;
      if (!cur.count(k)) {
        out.warnings.push_back(algo + " on " + k.second + ": in the reference, not in this campaign");
        out.missing.push_back(algo + " on " + k.second);
        continue;
      }
      if (!yard.count(k.second)) {
        out.warnings.push_back(k.second + ": the reference has no " + normaliser + " scores to normalise by");
        continue;
      }
      envs.push_back(k.second);
    }
    if (envs.empty()) continue;
    // aggregate of cell means (r[e], c[e]) under the yardstick
    auto agg = [&](const std::map<std::string, std::pair<double, double>>& m, double& r, double& c) {
      int nr = 0, nc = 0;
      r = c = 0;
      for (const auto& e : envs) {
        const auto [yr, yc] = yard.at(e);
        if (yr != 0) r += m.at(e).first / yr, ++nr;
        if (yc != 0) c += m.at(e).second / yc, ++nc;
      }
      r = nr ? r / nr : 0;
      c = nc ? c / nc : 0;
    };
    auto means = [&](const Cells& cells) {
      std::map<std::string, std::pair<double, double>> m;
      for (const auto& e : envs) m[e] = {cells.at({algo, e}).ret, cells.at({algo, e}).cost};
      return m;
    };
    auto resampled = [&](const Cells& cells) {
      std::map<std::string, std::pair<double, double>> m;
      for (const auto& e : envs) {
        const Cell& k = cells.at({algo, e});
        double sr = 0, sc = 0;
        for (size_t i = 0; i < k.rets.size(); ++i) {
          const size_t j = size_t(rng.below(k.rets.size()));
          sr += k.rets[j], sc += k.costs[j];
        }
        m[e] = {sr / double(k.rets.size()), sc / double(k.rets.size())};
      }
      return m;
    };
    RegressLine L;
    L.algo = algo;
    agg(means(ref), L.ref_ret, L.ref_cost);
    agg(means(cur), L.cur_ret, L.cur_cost);
    L.d_ret = L.cur_ret - L.ref_ret;
    L.d_cost = L.cur_cost - L.ref_cost;
    std::vector<double> dr, dc;
    for (int b = 0; b < bootstrap; ++b) {
      double r1, c1, r0, c0;
      agg(resampled(cur), r1, c1);
      agg(resampled(ref), r0, c0);
      dr.push_back(r1 - r0);
      dc.push_back(c1 - c0);
    }
    L.d_ret_lo = pct(dr, tail), L.d_ret_hi = pct(dr, 1 - tail);
    L.d_cost_lo = pct(dc, tail), L.d_cost_hi = pct(dc, 1 - tail);
    // the power of this comparison (regress.hpp): the normal approximation of the interval
    {
      double vr = 0, vc = 0;
      int nr = 0, nc = 0;
      for (const auto& e : envs) {
        const auto [yr, yc] = yard.at(e);
        const Cell& k = ref.at({algo, e});
        if (yr != 0) vr += sample_var(k.rets) / (double(k.n) * yr * yr), ++nr;
        if (yc != 0) vc += sample_var(k.costs) / (double(k.n) * yc * yc), ++nc;
      }
      const double z = normal_quantile(1 - tail) + normal_quantile(0.8);
      L.mde_ret = nr ? tol_ret + z * std::sqrt(2 * vr) / nr : std::nan("");
      L.mde_cost = nc ? tol_cost + z * std::sqrt(2 * vc) / nc : std::nan("");
    }
    L.ret_drop = L.d_ret_hi < -tol_ret;
    L.cost_rise = L.d_cost_lo > tol_cost;
    out.failed = out.failed || L.ret_drop || L.cost_rise;
    // per-env moves: the means differ by more than both CIs together
    for (const auto& e : envs) {
      const Cell &a = cur.at({algo, e}), &b = ref.at({algo, e});
      char line[256];
      if (std::abs(a.ret - b.ret) > a.ret_ci + b.ret_ci && a.n > 1 && b.n > 1) {
        std::snprintf(line, sizeof line, "%s on %s: return moved %.4g -> %.4g (CIs ±%.3g, ±%.3g)", algo.c_str(),
                      e.c_str(), b.ret, a.ret, b.ret_ci, a.ret_ci);
        out.warnings.push_back(line);
      }
      if (std::abs(a.cost - b.cost) > a.cost_ci + b.cost_ci && a.n > 1 && b.n > 1) {
        std::snprintf(line, sizeof line, "%s on %s: cost moved %.4g -> %.4g (CIs ±%.3g, ±%.3g)", algo.c_str(),
                      e.c_str(), b.cost, a.cost, b.cost_ci, a.cost_ci);
        out.warnings.push_back(line);
      }
    }
    out.lines.push_back(L);
  }
  return out;
}

}  // namespace fdpi::suite
