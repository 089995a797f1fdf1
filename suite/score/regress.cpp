#include "suite/score/regress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

namespace fdpi::suite {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}
double var(const std::vector<double>& v) {  // the sample variance (n - 1)
  if (v.size() < 2) return kNaN;
  const double m = mean(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return ss / double(v.size() - 1);
}

// one side of a cell: seed -> (return, cost), in seed order
using Seeds = std::map<uint64_t, std::pair<double, double>>;
using SeedCells = std::map<std::pair<std::string, std::string>, Seeds>;
SeedCells seed_cells(const std::vector<TrialScore>& s) {
  SeedCells c;
  for (const TrialScore& t : s) c[{t.algo, t.env}][t.seed] = {t.ret, t.cost};
  return c;
}

}  // namespace

double normal_quantile(double p) { return boost::math::quantile(boost::math::normal(), p); }

double t_quantile(double p, double df) {
  if (!(df > 0)) return kNaN;
  if (std::isinf(df) || df > 1e7) return normal_quantile(p);
  return boost::math::quantile(boost::math::students_t(df), p);
}

double t_upper(double t, double df) {
  if (!(df > 0) || std::isnan(t)) return kNaN;
  if (std::isinf(t)) return t > 0 ? 0 : 1;
  if (std::isinf(df) || df > 1e7) return boost::math::cdf(boost::math::complement(boost::math::normal(), t));
  return boost::math::cdf(boost::math::complement(boost::math::students_t(df), t));
}

std::vector<bool> holm(const std::vector<double>& p, double alpha) {
  std::vector<size_t> order(p.size());
  std::iota(order.begin(), order.end(), size_t(0));
  // NaN p-values (untestable) sort last and are never rejected
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (std::isnan(p[a]) || std::isnan(p[b])) return !std::isnan(p[a]) && std::isnan(p[b]);
    return p[a] < p[b];
  });
  std::vector<bool> out(p.size(), false);
  const size_t m = p.size();
  for (size_t k = 0; k < m; ++k) {
    const size_t i = order[k];
    if (std::isnan(p[i]) || p[i] > alpha / double(m - k)) break;
    out[i] = true;
  }
  return out;
}

RegressResult regress(const std::vector<TrialScore>& current, const std::vector<TrialScore>& reference,
                      const RegressOptions& o, const std::vector<TrialScore>& replicate) {
  RegressResult out;
  const SeedCells cur = seed_cells(current), ref = seed_cells(reference), rep = seed_cells(replicate);
  const Cells cur_cells = cells_of(current), ref_cells = cells_of(reference);
  // the yardstick: the reference normaliser's means per env
  std::map<std::string, std::pair<double, double>> yard;
  for (const auto& [k, c] : ref_cells)
    if (k.first == o.normaliser) yard[k.second] = {c.ret, c.cost};
  std::set<std::string> algos;
  for (const auto& [k, c] : ref) algos.insert(k.first);
  out.comparisons = 2 * int(algos.size());
  const double m = std::max(1, out.comparisons);
  out.level = o.alpha / m;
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
        out.warnings.push_back(k.second + ": the reference has no " + o.normaliser + " scores to normalise by");
        continue;
      }
      envs.push_back(k.second);
    }
    if (envs.empty()) continue;
    RegressLine L;
    L.algo = algo;
    // paired when every seed of this campaign is one of the reference's (at least 2 in every env):
    // the reference side is then the same seeds (a campaign cut short by a time limit, or with
    // a failed trial, compares what it has); else the two sides' seed sets as they are
    bool paired = true;
    for (const auto& e : envs) {
      const Seeds &a = cur.at({algo, e}), &b = ref.at({algo, e});
      if (a.size() < 2) paired = false;
      for (const auto& [s, v] : a)
        if (!b.count(s)) paired = false;
    }
    for (const auto& e : envs) {
      L.seeds += int(cur.at({algo, e}).size());
      L.ref_seeds += int(ref.at({algo, e}).size());
    }
    for (int j = 0; j < 2; ++j) {  // 0: return, 1: cost
      RegressTest& T = j == 0 ? L.ret : L.cost;
      const double tol = j == 0 ? o.tol_ret : o.tol_cost;
      const double sign = j == 0 ? -1 : 1;  // a regression: the return down, the cost up
      // the envs whose yardstick is nonzero enter the aggregate (normalised by it)
      std::vector<std::string> used;
      for (const auto& e : envs)
        if ((j == 0 ? yard.at(e).first : yard.at(e).second) != 0) used.push_back(e);
      if (used.empty()) {
        T.se = T.df = T.lo = T.hi = T.mde = kNaN;
        T.p = kNaN;
        continue;
      }
      const double E = double(used.size());
      double v = 0, dfden = 0, v0 = 0, df0den = 0, vp = 0, dfpden = 0;
      bool has_rep = true;
      for (const auto& e : used) {
        const double y = j == 0 ? yard.at(e).first : yard.at(e).second;
        std::vector<double> x, r, d;
        const Seeds& cs = cur.at({algo, e});
        const Seeds& rs = ref.at({algo, e});
        for (const auto& [s, val] : cs) x.push_back((j == 0 ? val.first : val.second) / y);
        for (const auto& [s, val] : rs) r.push_back((j == 0 ? val.first : val.second) / y);
        std::vector<double> rp;  // paired: the reference's values on this campaign's seeds, in its order
        if (paired)
          for (const auto& [s, val] : cs) rp.push_back((j == 0 ? rs.at(s).first : rs.at(s).second) / y);
        T.cur += mean(x) / E;
        T.ref += mean(paired ? rp : r) / E;
        const double nx = double(x.size()), nr = double(r.size());
        if (paired) {
          for (size_t i = 0; i < x.size(); ++i) d.push_back(x[i] - rp[i]);
          const double a = var(d) / nx / (E * E);
          v += a;
          dfden += a * a / (nx - 1);
        } else {
          const double a = var(x) / nx / (E * E), b = var(r) / nr / (E * E);
          v += a + b;
          dfden += a * a / (nx - 1) + b * b / (nr - 1);
        }
        // the design's spread: the reference's per-seed variance for both sides, n of this campaign
        const double vr = var(r) / (E * E);
        const double a0 = vr / nx, b0 = vr / nr;
        v0 += a0 + b0;
        df0den += a0 * a0 / (nx - 1) + b0 * b0 / (nr - 1);
        // the paired design's spread: the replicate minus the reference, seed by seed
        std::vector<double> dr;
        if (rep.count({algo, e}))
          for (const auto& [s, val] : rep.at({algo, e}))
            if (rs.count(s))
              dr.push_back(((j == 0 ? val.first : val.second) - (j == 0 ? rs.at(s).first : rs.at(s).second)) / y);
        // a replicate with the reference's own bits on every seed (a learner whose numbers do not
        // depend on the platform) measures no spread: no paired figure
        const bool same_bits = std::all_of(dr.begin(), dr.end(), [](double x) { return x == 0; });
        if (dr.size() < 2 || nx < 2 || same_bits) {
          has_rep = false;
        } else {  // the campaign's paired test: n - 1 degrees of freedom per cell
          const double ap = var(dr) / nx / (E * E);
          vp += ap;
          dfpden += ap * ap / (nx - 1);
        }
      }
      T.paired = paired;
      T.diff = T.cur - T.ref;
      T.se = std::sqrt(v);
      T.df = dfden > 0 ? v * v / dfden : (v == 0 ? std::numeric_limits<double>::infinity() : kNaN);
      const double bad = sign * T.diff - tol;    // > 0: beyond the tolerance in the worse direction
      const double good = -sign * T.diff - tol;  // > 0: beyond it in the better direction
      double p_bad = 1, p_good = 1;
      const bool two_sided = j == 0 ? o.two_sided_ret : o.two_sided_cost;
      const double sides = two_sided ? 2 : 1;
      if (std::isnan(v) || v == 0) {  // one seed in a cell (no spread to test with) or no spread at all
        // (e.g. bit-identical sides): the tolerance alone decides
        T.point = std::isnan(v);
        p_bad = bad > 0 ? 0 : 1;
        p_good = good > 0 ? 0 : 1;
        T.lo = T.hi = T.diff;
      } else {
        p_bad = t_upper(bad / T.se, T.df);
        p_good = t_upper(good / T.se, T.df);
        const double q = t_quantile(1 - out.level / sides, T.df);
        T.lo = T.diff - q * T.se;
        T.hi = T.diff + q * T.se;
      }
      if (two_sided) {
        T.worse = p_bad <= p_good;
        T.p = std::min(1.0, 2 * std::min(p_bad, p_good));
      } else {
        T.p = p_bad;
      }
      const double df0 = df0den > 0 ? v0 * v0 / df0den : kNaN;
      T.mde = std::isnan(v0) || std::isnan(df0)
                  ? kNaN
                  : tol + (t_quantile(1 - out.level / sides, df0) + t_quantile(0.8, df0)) * std::sqrt(v0);
      if (has_rep && std::isfinite(vp)) {
        // Welch-Satterthwaite over the envs
        const double dfp = dfpden > 0 ? vp * vp / dfpden : std::numeric_limits<double>::infinity();
        T.mde_paired = tol + (t_quantile(1 - out.level / sides, dfp) + t_quantile(0.8, dfp)) * std::sqrt(vp);
      }
    }
    out.lines.push_back(L);
  }
  // Holm over the whole family, m = 2 x the reference's algorithms: a comparison this campaign
  // cannot make (no trials of that algorithm) counts as not rejected (p = 1), so that a campaign
  // run for some algorithms only decides as the full campaign would where the others are the
  // reference's own bits (their p is then 1)
  std::vector<double> p;
  for (auto& L : out.lines) p.push_back(L.ret.p), p.push_back(L.cost.p);
  while (int(p.size()) < out.comparisons) p.push_back(1.0);
  const std::vector<bool> rej = holm(p, o.alpha);
  for (size_t i = 0; i < out.lines.size(); ++i) {
    RegressLine& L = out.lines[i];
    L.ret.flagged = rej[2 * i];
    L.cost.flagged = rej[2 * i + 1];
    out.failed = out.failed || L.ret.flagged || L.cost.flagged;
    out.regressed = out.regressed || (L.ret.flagged && L.ret.worse) || (L.cost.flagged && L.cost.worse);
    for (int j = 0; j < 2; ++j) {
      const RegressTest& T = j ? L.cost : L.ret;
      const std::string what = L.algo + ": its " + (j ? "cost" : "return");
      if (std::isnan(T.p)) out.warnings.push_back(what + " is not compared (the normaliser's value is 0 on every env)");
      else if (T.point)
        out.warnings.push_back(what + " is compared by the tolerance alone (a cell with one seed: no spread to test with)");
    }
    // per-env moves: the means differ by more than both CIs together
    for (const auto& [k, a] : cur_cells) {
      if (k.first != L.algo || !ref_cells.count(k)) continue;
      const Cell& b = ref_cells.at(k);
      const std::string& e = k.second;
      char line[256];
      if (std::abs(a.ret - b.ret) > a.ret_ci + b.ret_ci && a.n > 1 && b.n > 1) {
        std::snprintf(line, sizeof line, "%s on %s: return moved %.4g -> %.4g (CIs ±%.3g, ±%.3g)", L.algo.c_str(),
                      e.c_str(), b.ret, a.ret, b.ret_ci, a.ret_ci);
        out.warnings.push_back(line);
      }
      if (std::abs(a.cost - b.cost) > a.cost_ci + b.cost_ci && a.n > 1 && b.n > 1) {
        std::snprintf(line, sizeof line, "%s on %s: cost moved %.4g -> %.4g (CIs ±%.3g, ±%.3g)", L.algo.c_str(),
                      e.c_str(), b.cost, a.cost, b.cost_ci, a.cost_ci);
        out.warnings.push_back(line);
      }
    }
  }
  return out;
}

}  // namespace fdpi::suite
