#include "suite/score/score.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "sim/core/rng.hpp"

namespace fdpi::suite {
namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s / double(v.size());
}
double ci(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  const double m = mean(v);
  double sq = 0;
  for (double x : v) sq += (x - m) * (x - m);
  return t975(int(v.size()) - 1) * std::sqrt(sq / double(v.size() - 1)) / std::sqrt(double(v.size()));
}
}  // namespace

TrialScore score_rows(const std::vector<double>& ret, const std::vector<double>& cost) {
  if (ret.size() != cost.size() || ret.empty()) throw std::invalid_argument("score: needs evaluation rows");
  TrialScore s;
  const size_t n = ret.size(), k = std::max<size_t>(1, (n + 9) / 10);
  for (size_t i = n - k; i < n; ++i) s.ret += ret[i] / double(k), s.cost += cost[i] / double(k);
  s.rows = long(k);
  return s;
}

TrialScore score_all_rows(const std::vector<double>& ret, const std::vector<double>& cost) {
  if (ret.size() != cost.size() || ret.empty()) throw std::invalid_argument("score: needs evaluation rows");
  TrialScore s;
  for (size_t i = 0; i < ret.size(); ++i) s.ret += ret[i] / double(ret.size()), s.cost += cost[i] / double(ret.size());
  s.rows = long(ret.size());
  return s;
}

double t975(int df) {
  // t_{0.975, df}: the standard table for df ≤ 30, then the Cornish–Fisher expansion in 1/df
  static const double t[31] = {0,      12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                               2.201,  2.179,  2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080,
                               2.074,  2.069,  2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) throw std::invalid_argument("t975: df must be >= 1");
  if (df <= 30) return t[df];
  const double z = 1.959963984540054, n = df;
  return z + (z * z * z + z) / (4 * n) + (5 * std::pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * n * n);
}

Cells cells_of(const std::vector<TrialScore>& scores) {
  Cells c;
  for (const TrialScore& s : scores) {
    Cell& k = c[{s.algo, s.env}];
    k.rets.push_back(s.ret);
    k.costs.push_back(s.cost);
  }
  for (auto& [key, k] : c) {
    k.n = int(k.rets.size());
    k.ret = mean(k.rets);
    k.cost = mean(k.costs);
    k.ret_ci = ci(k.rets);
    k.cost_ci = ci(k.costs);
  }
  return c;
}

Normalised normalise(const Cells& cells, const NormaliseOptions& o) {
  Normalised out;
  const std::string cost_form = o.safety_gym ? "max(0, C - d) / max(eps, C_norm - d) with d = " +
                                                   std::to_string(o.cost_limit) + ", eps = " + std::to_string(o.eps)
                                             : "C / C_norm";
  const std::string norm = o.table.empty() ? o.normaliser : "the stored normaliser table";
  out.formula = "per env: return R / R_norm and cost " + cost_form + ", where R_norm, C_norm are " + norm +
                "'s mean last-10 % scores on that env; then the arithmetic mean over envs (envs where the " +
                "normaliser's value is 0 are left out of that average); 95 % CI: stratified bootstrap over seeds (" +
                std::to_string(o.bootstrap) + " resamples)";
  std::set<std::string> algos, envs;
  for (const auto& [key, c] : cells) algos.insert(key.first), envs.insert(key.second);
  // the normaliser's per-seed scores on an env (empty: from the table)
  auto norm_cell = [&](const std::string& env) -> const Cell* {
    if (!o.table.empty()) return nullptr;
    const auto it = cells.find({o.normaliser, env});
    return it == cells.end() ? nullptr : &it->second;
  };
  auto cost_term = [&](double c, double cn, bool& ok) {
    if (o.safety_gym) {
      ok = true;
      return std::max(0.0, c - o.cost_limit) / std::max(o.eps, cn - o.cost_limit);
    }
    ok = cn != 0;
    return ok ? c / cn : kNaN;
  };
  // the aggregate of one algorithm from per-env means (the normaliser's means given)
  auto aggregate = [&](const std::string& algo, const std::map<std::string, double>& r, const std::map<std::string, double>& c,
                       const std::map<std::string, double>& rn, const std::map<std::string, double>& cn, double& ret,
                       double& cost, int& nr, int& nc, std::vector<std::string>* why) {
    ret = cost = 0;
    nr = nc = 0;
    for (const auto& [env, rv] : r) {
      if (!rn.count(env)) {
        if (why) why->push_back(env + ": no normaliser score");
        continue;
      }
      if (rn.at(env) != 0) {
        ret += rv / rn.at(env);
        ++nr;
        if (why) out.per_env[{algo, env}].first = rv / rn.at(env);
      } else if (why) {
        why->push_back(env + ": the normaliser's return is 0 (left out of the return average)");
      }
      bool ok = false;
      const double t = cost_term(c.at(env), cn.at(env), ok);
      if (ok) {
        cost += t;
        ++nc;
        if (why) out.per_env[{algo, env}].second = t;
      } else if (why) {
        why->push_back(env + ": the normaliser's cost is 0 (left out of the cost average)");
      }
    }
    ret = nr ? ret / nr : kNaN;
    cost = nc ? cost / nc : kNaN;
  };
  std::map<std::string, double> rn, cn;
  for (const auto& env : envs) {
    if (!o.table.empty()) {
      if (o.table.count(env)) rn[env] = o.table.at(env).first, cn[env] = o.table.at(env).second;
    } else if (const Cell* k = norm_cell(env)) {
      rn[env] = k->ret, cn[env] = k->cost;
    }
  }
  for (const auto& env : envs)
    if (const Cell* k = norm_cell(env); k && k->n > 1) {
      if (std::abs(k->ret) <= k->ret_ci)
        out.warnings.push_back(env + ": the normaliser's return " + std::to_string(k->ret) + " ± " +
                               std::to_string(k->ret_ci) + " includes 0, so return ratios there are unstable");
      if (!o.safety_gym && k->cost != 0 && std::abs(k->cost) <= k->cost_ci)
        out.warnings.push_back(env + ": the normaliser's cost " + std::to_string(k->cost) + " ± " +
                               std::to_string(k->cost_ci) + " includes 0, so cost ratios there are unstable");
    }
  sim::Rng rng(o.seed);
  for (const auto& algo : algos) {
    std::map<std::string, double> r, c;
    for (const auto& env : envs) {
      const auto it = cells.find({algo, env});
      if (it != cells.end()) r[env] = it->second.ret, c[env] = it->second.cost;
    }
    for (const auto& env : envs) out.per_env[{algo, env}] = {kNaN, kNaN};
    Aggregate a;
    a.algo = algo;
    aggregate(algo, r, c, rn, cn, a.ret, a.cost, a.envs_ret, a.envs_cost, &a.left_out);
    // stratified bootstrap: resample the seeds of every cell (and of the normaliser's)
    std::vector<double> br, bc;
    for (int b = 0; b < o.bootstrap; ++b) {
      std::map<std::string, double> r2, c2, rn2 = rn, cn2 = cn;
      for (const auto& [env, v] : r) {
        const Cell& k = cells.at({algo, env});
        // one draw of seed indices shared by return and cost (they come from the same trials)
        double sr = 0, sc = 0;
        for (size_t i = 0; i < k.rets.size(); ++i) {
          const size_t j = size_t(rng.below(k.rets.size()));
          sr += k.rets[j], sc += k.costs[j];
        }
        r2[env] = sr / double(k.rets.size()), c2[env] = sc / double(k.rets.size());
        if (const Cell* nk = norm_cell(env); nk && algo != o.normaliser) {
          double nr = 0, nc = 0;
          for (size_t i = 0; i < nk->rets.size(); ++i) {
            const size_t j = size_t(rng.below(nk->rets.size()));
            nr += nk->rets[j], nc += nk->costs[j];
          }
          rn2[env] = nr / double(nk->rets.size()), cn2[env] = nc / double(nk->rets.size());
        } else if (algo == o.normaliser && o.table.empty()) {
          rn2[env] = r2[env], cn2[env] = c2[env];
        }
      }
      double x, y;
      int n1, n2;
      aggregate(algo, r2, c2, rn2, cn2, x, y, n1, n2, nullptr);
      if (std::isfinite(x)) br.push_back(x);
      if (std::isfinite(y)) bc.push_back(y);
    }
    auto pct = [](std::vector<double>& v, double q) {
      if (v.empty()) return kNaN;
      std::sort(v.begin(), v.end());
      const double pos = q * double(v.size() - 1);
      const size_t i = size_t(pos);
      const double f = pos - double(i);
      return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
    };
    a.ret_lo = pct(br, 0.025), a.ret_hi = pct(br, 0.975);
    a.cost_lo = pct(bc, 0.025), a.cost_hi = pct(bc, 0.975);
    out.by_algo[algo] = a;
  }
  return out;
}

}  // namespace fdpi::suite
