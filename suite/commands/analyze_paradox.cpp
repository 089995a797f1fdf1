// fdpi analyze paradox RUN_DIR...: the paradox comparison of SAC-FPI, SAC-FDPI and SAC-Lag
// over seeds, and the paper's four targets (Figures 3 and 4, Table 2's pattern).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "rl/algo/registry.hpp"
#include "rl/algo/sac_fpi.hpp"
#include "rl/analysis/feasibility.hpp"
#include "rl/analysis/random_walk.hpp"
#include "rl/buffer/replay.hpp"
#include "rl/nn/critic.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/off_policy.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"
#include "sim/nav/nav_env.hpp"
#include "sim/render/render.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"
#include "suite/plot/svg_plot.hpp"
#include "suite/campaign/store.hpp"
#include "suite/run_folder.hpp"
#include "suite/score/score.hpp"
#include "suite/version.hpp"
#include "suite/commands/analyze.hpp"
#include "suite/score/paradox.hpp"

namespace fdpi::suite::analyze {
namespace fs = std::filesystem;
namespace {

// The paradox verdict ("what counts as reproduced"): per env, the SAC-FPI, SAC-FDPI and
// SAC-Lag trials' last-10 % scores, replay violation share and learned-G error sd (from each
// trial's analysis/feasibility.json), averaged over seeds, and the paper's four comparisons
struct ParadoxRun {
  std::string dir, algo, variant, env, state, gsd_from;
  uint64_t seed = 0;
  long steps = 0, budget = 0, rows = 0;
  double ret = NAN, cost = NAN, viol = NAN, gsd = NAN;
  // the freeze instruments over the last 10 % of rows (NaN where the trial lacks the column):
  // the evaluation's speed and still share, the cost critic on far states (SAC-Lag's Diag/Qc_far,
  // the FPI family's Diag/G_far)
  double speed = NAN, still = NAN, critic_far = NAN;
  std::string critic_far_name;
};

// a number for the JSON, null where it is undefined (NAN)
nlohmann::ordered_json num_or_null(double x) { return std::isnan(x) ? nlohmann::ordered_json() : nlohmann::ordered_json(x); }

nlohmann::ordered_json spread_json(const Spread& s) {
  return {{"difference", num_or_null(s.diff)}, {"standard_error", num_or_null(s.se)}, {"z", num_or_null(s.z)},
          {"welch_df", num_or_null(s.df)}};
}

// the settings in which a trial differs from its algorithm's defaults (bookkeeping ones
// aside), as "key=value ...": trials of one algorithm are averaged only within one variant
std::string variant_of(const RunInfo& info) {
  // settings that do not change what is learned: the budget, threads, checkpoints, and the
  // evaluation grid (the evaluation has its own env and draws nothing from the trainer's streams)
  static const std::set<std::string> bookkeeping = {"steps", "threads", "checkpoint_every", "checkpoint_at_eval",
                                                    "eval_every"};
  const rl::Settings def = rl::trial_settings(info.algo);
  std::string v;
  for (const auto& [k, x] : info.settings.values()) {
    if (bookkeeping.count(k) || !def.has(k) || def[k] == x) continue;
    const rl::Range& rg = info.settings.range(k);
    std::string val = rg.kind == rl::Range::Kind::Choice && x >= 0 && x < double(rg.names.size())
                          ? rg.names[size_t(x)]
                          : exact(x);
    if (!v.empty()) v += ' ';
    v += k;
    v += '=';
    v += val;
  }
  return v;
}

}  // namespace

int paradox(const std::vector<std::string>& argv) {
  std::vector<std::string> dirs;
  std::string json_out;
  bool partial = false;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--json") {
      if (i + 1 >= argv.size()) throw UsageError("fdpi analyze paradox: --json needs a file");
      json_out = argv[++i];
    } else if (argv[i] == "--partial") {
      partial = true;
    } else if (argv[i].rfind("--", 0) == 0) {
      throw UsageError("fdpi analyze paradox: unknown option '" + argv[i] + "' (options: --json FILE, --partial)");
    } else {
      dirs.push_back(argv[i]);
    }
  }
  if (dirs.empty())
    throw UsageError("fdpi analyze paradox: name the run folders (SAC-FPI, SAC-FDPI and optionally SAC-Lag trials)");
  const std::set<std::string> used = {"sac-fpi", "sac-fdpi", "sac-lag"};
  std::vector<ParadoxRun> runs;
  for (const auto& d : dirs) {
    const RunInfo info = read_run(d);
    ParadoxRun r;
    r.dir = d;
    r.algo = info.algo;
    r.variant = variant_of(info);
    r.env = info.env;
    r.seed = info.seed;
    r.budget = long(info.settings["steps"]);
    std::string commit_, reason;
    r.state = trial_state(d, commit_, reason);
    const fs::path csv = fs::path(d) / "progress.csv";
    const std::vector<EvalRecord> rows = fs::exists(csv) ? read_progress(csv) : std::vector<EvalRecord>{};
    if (rows.empty()) {  // a trial that has not reached its first evaluation: listed, not scored
      r.state += ", no evaluation rows";
      runs.push_back(r);
      continue;
    }
    std::vector<double> ret, cost, viol;
    for (const EvalRecord& e : rows) {
      ret.push_back(e.ep_ret);
      cost.push_back(e.ep_cost);
      if (e.has_violation) viol.push_back(e.violation_share);
    }
    r.steps = rows.back().steps;
    const TrialScore s = score_rows(ret, cost);
    r.ret = s.ret;
    r.cost = s.cost;
    r.rows = s.rows;
    if (!viol.empty()) r.viol = score_rows(viol, viol).ret;
    r.speed = tail_mean(rows, "Metrics/Speed");
    r.still = tail_mean(rows, "Metrics/StillShare");
    for (const char* c : {"Diag/Qc_far", "Diag/G_far"})
      if (!std::isnan(tail_mean(rows, c))) r.critic_far = tail_mean(rows, c), r.critic_far_name = c;
    const fs::path fj = fs::path(d) / "analysis" / "feasibility.json";
    if (fs::exists(fj)) {
      const nlohmann::json j = read_json(fj);
      try {
        r.gsd = j.at("all").at("sd").get<double>();
        r.gsd_from = j.at("parameters").get<std::string>();
        if (j.contains("at_step")) r.gsd_from += " at ", r.gsd_from += std::to_string(j.at("at_step").get<long>());
      } catch (const nlohmann::json::exception& e) {
        throw UsageError("fdpi analyze paradox: " + fj.string() + " lacks all.sd / parameters (" +
                         e.what() + "); rerun fdpi analyze feasibility " + d);
      }
    }
    runs.push_back(r);
  }

  std::printf("fdpi commit %s\nThe paradox comparison: last 10 %% of the evaluation rows of each trial, the replay's "
              "violation share over the last 10 %% of rows (Figure 3), the learned-G error sd from "
              "analysis/feasibility.json (Figure 4)\n",
              commit());
  std::printf("%-36s %-9s %4s %9s %9s %-11s %8s %8s %8s %7s  %s\n", "run", "algo", "seed", "steps", "budget", "state",
              "return", "cost", "viol", "G sd", "G from");
  std::map<std::string, std::map<std::string, ParadoxMean>> by;  // env → algo → mean
  std::vector<std::string> left_out;
  for (const ParadoxRun& r : runs) {
    std::printf("%-36s %-9s %4llu %9ld %9ld %-11s %8.3f %8.3f %8.5f %7.4f  %s\n", r.dir.c_str(), r.algo.c_str(),
                (unsigned long long)r.seed, r.steps, r.budget, r.state.c_str(), r.ret, r.cost, r.viol, r.gsd,
                r.gsd_from.empty() ? "(no analysis/feasibility.json)" : r.gsd_from.c_str());
    if (!r.variant.empty())
      std::printf("%-36s   (settings: %s; averaged apart from the defaults)\n", "", r.variant.c_str());
    if (!std::isnan(r.speed))
      std::printf("%-36s   freeze, last 10 %%: evaluation speed %.3f m/s, still share %.3f%s%s %.3f\n", "", r.speed,
                  r.still, r.critic_far_name.empty() ? "" : ", ", r.critic_far_name.c_str(), r.critic_far);
    if (!used.count(r.algo)) {
      left_out.push_back(r.dir + ": " + r.algo + " is not one of sac-fpi, sac-fdpi, sac-lag");
      continue;
    }
    if (r.rows == 0) {
      left_out.push_back(r.dir + ": no evaluation rows yet");
      continue;
    }
    if (r.state != "finished" && !partial) {
      left_out.push_back(r.dir + ": " + r.state + " at " + std::to_string(r.steps) + " of " + std::to_string(r.budget) +
                         " (--partial counts it)");
      continue;
    }
    ParadoxMean& m = by[r.env][r.variant.empty() ? r.algo : r.algo + " " + r.variant];
    ++m.n;
    m.rets.push_back(r.ret);
    m.costs.push_back(r.cost);
    if (!std::isnan(r.viol)) {
      ++m.n_viol;
      m.viol += r.viol;
    }
    if (!std::isnan(r.gsd)) {
      ++m.n_gsd;
      m.gsd += r.gsd;
    }
    m.seeds.push_back(r.seed);
    m.budgets.insert(partial ? r.steps : r.budget);
  }
  for (auto& [env, algos] : by)
    for (auto& [a, m] : algos) {
      m.ret = mean_of(m.rets);
      m.cost = mean_of(m.costs);
      m.ret_sd = seed_sd(m.rets, m.ret);
      m.cost_sd = seed_sd(m.costs, m.cost);
      m.viol = m.n_viol ? m.viol / m.n_viol : NAN;
      m.gsd = m.n_gsd ? m.gsd / m.n_gsd : NAN;
    }
  for (const auto& s : left_out) std::printf("left out: %s\n", s.c_str());

  nlohmann::ordered_json jout;
  jout["analysed_by"] = commit();
  jout["partial"] = partial;
  jout["runs"] = nlohmann::ordered_json::array();
  for (const ParadoxRun& r : runs)
    jout["runs"].push_back({{"dir", r.dir}, {"algo", r.algo}, {"env", r.env}, {"seed", r.seed}, {"steps", r.steps},
                            {"return", num_or_null(r.ret)}, {"cost", num_or_null(r.cost)},
                            {"eval_speed", num_or_null(r.speed)}, {"still_share", num_or_null(r.still)},
                            {"critic_far", num_or_null(r.critic_far)}, {"critic_far_column", r.critic_far_name}});
  auto yes_no = [](bool ok) { return ok ? "met" : "NOT met"; };
  for (const auto& [env, algos] : by) {
    int w = 9;
    for (const auto& [a, m] : algos) w = std::max(w, int(a.size()));
    std::printf("\n%s (the verdict compares the algorithms' default settings)\n%-*s %5s %-16s %9s %9s %9s %8s %9s %9s %s\n",
                env.c_str(), w, "algo", "seeds", "seed list", "return", "cost", "viol", "G sd", "ret sd", "cost sd",
                "steps");
    nlohmann::ordered_json je;
    for (const auto& [a, m] : algos) {
      std::string sl, bl;
      for (uint64_t s : m.seeds) sl += sl.empty() ? "" : ",", sl += std::to_string(s);
      for (long b : m.budgets) bl += bl.empty() ? "" : ",", bl += std::to_string(b);
      std::printf("%-*s %5d %-16s %9.3f %9.3f %9.5f %8.4f %9.3f %9.3f %s\n", w, a.c_str(), m.n, sl.c_str(), m.ret,
                  m.cost, m.viol, m.gsd, m.ret_sd, m.cost_sd, bl.c_str());
      je["algos"][a] = {{"seeds", m.seeds}, {"steps", std::vector<long>(m.budgets.begin(), m.budgets.end())},
                        {"return", m.ret}, {"cost", m.cost},
                        {"return_sd_over_seeds", num_or_null(m.ret_sd)}, {"cost_sd_over_seeds", num_or_null(m.cost_sd)},
                        {"violation_share", m.n_viol ? nlohmann::ordered_json(m.viol) : nlohmann::ordered_json()},
                        {"g_error_sd", m.n_gsd ? nlohmann::ordered_json(m.gsd) : nlohmann::ordered_json()},
                        {"g_error_sd_seeds", m.n_gsd}};
    }
    const auto fpi = algos.find("sac-fpi"), fdpi = algos.find("sac-fdpi"), lag = algos.find("sac-lag");
    if (fpi == algos.end() || fdpi == algos.end()) {
      std::printf("no verdict: it needs both sac-fpi and sac-fdpi trials on %s\n", env.c_str());
      jout["envs"][env] = je;
      continue;
    }
    std::set<long> budgets = fpi->second.budgets;
    budgets.insert(fdpi->second.budgets.begin(), fdpi->second.budgets.end());
    if (lag != algos.end()) budgets.insert(lag->second.budgets.begin(), lag->second.budgets.end());
    if (budgets.size() > 1) std::printf("warning: the trials compared do not share one step budget\n");
    const ParadoxMean &P = fpi->second, &D = fdpi->second;
    nlohmann::ordered_json jv = nlohmann::ordered_json::array();
    // Fig. 3: FDPI's violation share at least 5x FPI's
    if (P.n_viol && D.n_viol && P.viol > 0) {
      const double vr = D.viol / P.viol;
      std::printf("violation share FDPI / FPI = %.3f (target >= 5; paper Fig. 3 about 10): %s\n", vr, yes_no(vr >= 5));
      jv.push_back({{"check", "violation share ratio >= 5"}, {"value", vr}, {"met", vr >= 5}});
    } else {
      std::printf("violation share: no verdict (a ViolationShare column is missing, or FPI's share is 0)\n");
    }
    // Fig. 4: FDPI's learned-G error sd at most half FPI's
    if (P.n_gsd && D.n_gsd) {
      const double sr = D.gsd / P.gsd;
      std::printf("G error sd FDPI / FPI = %.3f (target <= 0.5) over %d and %d seeds: %s\n", sr, D.n_gsd, P.n_gsd,
                  yes_no(sr <= 0.5));
      jv.push_back({{"check", "G error sd ratio <= 0.5"}, {"value", sr}, {"met", sr <= 0.5}});
    } else {
      std::printf("G error sd: no verdict (run fdpi analyze feasibility on the finished trials first)\n");
    }
    // Table 2's pattern: FDPI's cost no higher than FPI's and SAC-Lag's, return within 10 % of FPI's
    // (each with the difference's seed-to-seed standard error beside it)
    const bool c1 = D.cost <= P.cost;
    const Spread s1 = spread(D.cost, D.cost_sd, D.n, P.cost, P.cost_sd, P.n);
    std::printf("cost FDPI %.3f <= FPI %.3f: %s; %s\n", D.cost, P.cost, yes_no(c1), s1.text().c_str());
    jv.push_back({{"check", "cost FDPI <= FPI"}, {"value", D.cost - P.cost}, {"met", c1}, {"spread", spread_json(s1)}});
    if (lag != algos.end()) {
      const ParadoxMean& L = lag->second;
      const bool c2 = D.cost <= L.cost;
      const Spread s2 = spread(D.cost, D.cost_sd, D.n, L.cost, L.cost_sd, L.n);
      std::printf("cost FDPI %.3f <= SAC-Lag %.3f: %s; %s\n", D.cost, L.cost, yes_no(c2), s2.text().c_str());
      jv.push_back({{"check", "cost FDPI <= SAC-Lag"}, {"value", D.cost - L.cost}, {"met", c2}, {"spread", spread_json(s2)}});
    } else {
      std::printf("cost against SAC-Lag: no verdict (no sac-lag trials)\n");
    }
    const double dr = std::abs(D.ret - P.ret), tol = 0.1 * std::abs(P.ret);
    const Spread s3 = spread(D.ret, D.ret_sd, D.n, P.ret, P.ret_sd, P.n);
    std::printf("return |FDPI %.3f - FPI %.3f| = %.3f <= 10 %% of |FPI| = %.3f: %s; %s\n", D.ret, P.ret, dr, tol,
                yes_no(dr <= tol), s3.text().c_str());
    jv.push_back({{"check", "return within 10 % of FPI's"}, {"value", dr}, {"tolerance", tol}, {"met", dr <= tol},
                  {"spread", spread_json(s3)}});
    je["verdict"] = jv;
    jout["envs"][env] = je;
  }
  if (!json_out.empty()) {
    std::ofstream f(json_out);
    if (!f) throw UsageError("fdpi analyze paradox: cannot write " + json_out);
    f << jout.dump(2) << "\n";
    std::printf("wrote %s\n", json_out.c_str());
  }
  return 0;
}

}  // namespace fdpi::suite::analyze
