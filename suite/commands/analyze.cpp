// fdpi analyze: the paper's instruments.
//   random-walk          Appendix A.3 simulated beside its closed forms, and Theorem 1's bound
//                        beside the measured Monte Carlo error
//   feasibility RUN_DIR  Figure 4: the trial's learned max(G1, G2) against the true discounted
//                        CDF of rollouts of its final policy
//   violation RUN_DIR... Figure 3: the replay's violation share over the last 10 % of training
//   trajectories RUN_DIR Figure 5: primal and dual policies from the same start state
//   cost-fit RUN_DIR     does a network of G's shape generalise the one-step cost, from the
//                        whole observation, the hazard lidar only, its largest bin, or the rest?
//   paradox RUN_DIR...   the paradox verdict: FPI, FDPI and SAC-Lag over seeds, the paper's
//                        four comparisons (Figures 3 and 4, Table 2's pattern)
//   g-fit RUN_DIR        policy evaluation of G alone on a checkpoint's replay, the policy
//                        fixed, for each twin reduction of the target (the paradox diagnosis)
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

namespace fdpi::suite {
namespace analyze {
namespace fs = std::filesystem;

std::vector<double> parse_list(const std::string& s, const std::string& what) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x))
      throw UsageError("fdpi analyze: " + what + " must be a comma-separated list of numbers, got '" + s + "'");
    v.push_back(x);
  }
  if (v.empty() || (!s.empty() && s.back() == ','))
    throw UsageError("fdpi analyze: " + what + " must be a comma-separated list of numbers, got '" + s + "'");
  return v;
}

rl::analysis::Rollouts rollouts(const std::string& env_id, rl::OffPolicyAlgorithm<float>* algo, long states, int tail,
                                uint64_t seed, bool det, double gamma_c) {
  const int T = sim::find_env(env_id) ? sim::find_env(env_id)->spec.max_steps : 0;
  if (T > 0 && tail >= T)  // every time-limited episode would be left out whole: no state ever kept
    throw UsageError("fdpi analyze: --tail " + std::to_string(tail) + " leaves nothing of " + env_id + "'s episodes of " +
                     std::to_string(T) + " steps; --tail takes 0 to " + std::to_string(T - 1));
  return rl::analysis::roll_out(env_id, algo, states, tail, seed, det, gamma_c);
}

int random_walk(const std::vector<std::string>& argv) {
  const Args args(argv, {"p", "L", "samples", "seed", "gamma", "K", "reps", "csv"}, {}, "fdpi analyze random-walk");
  const auto ps = parse_list(args.str("p", "0.55,0.6,0.7,0.8,0.9"), "--p");
  const auto Ls = parse_list(args.str("L", "1,2,5,10,20"), "--L");
  const long samples = long(args.integer("samples", 200000, 2, 100000000));
  const uint64_t seed = args.seed("seed", 0);
  const auto gammas = parse_list(args.str("gamma", "0.97,0.99"), "--gamma");
  const auto Ks = parse_list(args.str("K", "16,256"), "--K");
  const int reps = int(args.integer("reps", 2000, 10, 10000000));
  for (double p : ps)
    if (!(p > 0.5 && p <= 1)) throw UsageError("fdpi analyze random-walk: --p values must lie in (0.5, 1]");
  for (double L : Ls)
    if (L < 1 || L != std::floor(L) || L > 1e6) throw UsageError("fdpi analyze random-walk: --L values must be integers >= 1");
  for (double g : gammas)
    if (!(g > 0 && g < 1)) throw UsageError("fdpi analyze random-walk: --gamma values must lie in (0, 1)");
  for (double k : Ks)
    if (k < 1 || k != std::floor(k)) throw UsageError("fdpi analyze random-walk: --K values must be integers >= 1");

  std::printf("One-dimensional random walk (paper Appendix A.3): x' = x + 1 w.p. p, x - 1 otherwise; x = L violates.\n");
  std::printf("%ld walks per cell (seed %llu); r measured on one continuous walk of 50 mu_N x 10,000 steps, reset at L.\n",
              samples, (unsigned long long)seed);
  std::printf("var(N): the appendix's L^2 sigma_M^2 and the sum of L independent passages, L sigma_M^2; z = (simulated - formula) / s.e.\n\n");
  std::printf("%5s %4s | %10s %10s %6s | %12s %12s %8s | %12s %8s | %9s %9s\n", "p", "L", "mean N", "mu_N", "z", "var N",
              "L^2 s2_M", "z", "L s2_M", "z", "r sim", "1/mu_N");
  std::FILE* csv = nullptr;
  if (args.has("csv")) {
    csv = std::fopen(args.str("csv", "").c_str(), "w");
    if (!csv) throw std::runtime_error("cannot write " + args.str("csv", ""));
    std::fprintf(csv, "p,L,samples,mean_N,se_mean,mu_N,var_N,se_var,var_paper,var_sum,var_of_r_paper,var_of_r_sum,r_sim,r\n");
  }
  int cell = 0;
  double worst_sum = 0, best_paper = 1e300;
  for (double p : ps)
    for (double Ld : Ls) {
      const int L = int(Ld);
      const rl::analysis::WalkClosedForm c = rl::analysis::walk_closed_form(p, L);
      long cut = 0;
      const long cont = long(std::min(5e7, 50 * c.mu_n * 10000));
      const rl::analysis::WalkSample w =
          rl::analysis::simulate_walk(p, L, samples, cont, sim::derive_seed(seed, uint64_t(cell++)), 1L << 40, cut);
      const double zm = (w.mean - c.mu_n) / w.se_mean, zp = (w.var - c.var_n_paper) / w.se_var,
                   zs = (w.var - c.var_n_sum) / w.se_var;
      if (L > 1) best_paper = std::min(best_paper, std::abs(zp));
      worst_sum = std::max(worst_sum, std::abs(zs));
      std::printf("%5.2f %4d | %10.3f %10.3f %6.2f | %12.2f %12.2f %8.1f | %12.2f %8.2f | %9.6f %9.6f\n", p, L, w.mean,
                  c.mu_n, zm, w.var, c.var_n_paper, zp, c.var_n_sum, zs, w.r_continuous, c.r);
      if (csv)
        std::fprintf(csv, "%g,%d,%ld,%.9g,%.6g,%.9g,%.9g,%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", p, L, samples, w.mean,
                     w.se_mean, c.mu_n, w.var, w.se_var, c.var_n_paper, c.var_n_sum, c.var_of_r_paper, c.var_of_r_sum,
                     w.r_continuous, c.r);
    }
  std::printf("\nverdict: the simulated var(N) matches L sigma_M^2 = 4p(1-p)L/(2p-1)^3 (largest |z| %.2f) and not the\n"
              "appendix's L^2 sigma_M^2 (smallest |z| for L > 1: %.1f). N is the sum of L independent first passages,\n"
              "so var(N) = L var(M); the appendix's 'N = LM' treats it as L times one passage. As a function of\n"
              "r = 1/mu_N: var(N) = 4p(1-p)/(2p-1)^2 / r, not 4p(1-p)/(2p-1) / r^2. Either way var(N) grows as r falls\n"
              "at fixed p, which is the appendix's qualitative conclusion.\n\n",
              worst_sum, best_paper);
  std::printf("Theorem 1 on the same walk (x = 0): F = E[gamma^N] exactly; F_hat = mean of gamma^N over K walks,\n"
              "E|F_hat - F|/F over %d repetitions; bounds with the true mu_N and var(N):\n"
              "  appendix A.1: |ln g| sigma_N / sqrt(K) + (ln g)^2 var(N) / g^mu_N\n"
              "  eq. (7) as printed in the main text: |ln g| var(N) / sqrt(K) + (ln g)^2 var(N) / g^mu_N\n\n",
              reps);
  std::printf("%5s %4s %6s %5s | %10s | %11s %11s\n", "p", "L", "gamma", "K", "measured", "bound A.1", "bound (7)");
  for (double p : ps)
    for (double Ld : Ls)
      for (double g : gammas)
        for (double K : Ks) {
          const int L = int(Ld);
          const auto e = rl::analysis::mc_relative_error(p, L, g, int(K), reps, sim::derive_seed(seed, uint64_t(cell++)));
          std::printf("%5.2f %4d %6.3f %5d | %10.5f | %11.5g %11.5g\n", p, L, g, int(K), e.measured, e.bound_appendix,
                      e.bound_eq7);
        }
  if (csv) std::fclose(csv);
  return 0;
}

namespace {

// the replay's violation share over the last 10 % of a run's progress rows (the same rows
// the suite scores)
bool last_tenth_violation(const fs::path& csv, double& mean, long& rows) {
  std::vector<double> v;
  for (const EvalRecord& r : read_progress(csv))
    if (r.has_violation) v.push_back(r.violation_share);
  if (v.empty()) return false;
  const TrialScore s = score_rows(v, v);
  mean = s.ret;
  rows = s.rows;
  return true;
}

}  // namespace

int violation(const std::vector<std::string>& argv) {
  std::vector<std::string> dirs;
  std::string svg;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--svg") {
      if (i + 1 >= argv.size()) throw UsageError("fdpi analyze violation: --svg needs a file");
      svg = argv[++i];
    } else if (argv[i].rfind("--", 0) == 0) {
      throw UsageError("fdpi analyze violation: unknown option '" + argv[i] + "' (options: --svg FILE)");
    } else {
      dirs.push_back(argv[i]);
    }
  }
  if (dirs.empty()) throw UsageError("fdpi analyze violation: name one or more run folders");
  std::printf("Violation share of the replay buffer over the last 10 %% of progress rows (paper Figure 3)\n");
  std::printf("%-44s %-10s %-24s %6s %6s %10s\n", "run", "algo", "env", "seed", "rows", "share");
  std::map<std::pair<std::string, std::string>, std::vector<double>> by;
  for (const auto& d : dirs) {
    const RunInfo r = read_run(d);
    double m = 0;
    long n = 0;
    if (!fs::exists(fs::path(d) / "progress.csv") || !last_tenth_violation(fs::path(d) / "progress.csv", m, n)) {
      std::printf("%-44s %-10s %-24s %6llu %6s %10s\n", d.c_str(), r.algo.c_str(), r.env.c_str(),
                  (unsigned long long)r.seed, "-", "(none)");
      continue;
    }
    by[{r.env, r.algo}].push_back(m);
    std::printf("%-44s %-10s %-24s %6llu %6ld %10.5f\n", d.c_str(), r.algo.c_str(), r.env.c_str(),
                (unsigned long long)r.seed, n, m);
  }
  std::printf("\n%-24s %-12s %6s %10s %10s\n", "env", "algo", "seeds", "mean", "sd");
  plot::Chart c;
  c.title = "Violation share of the replay, last 10 % of training";
  c.ylabel = "share of violating samples";
  c.xlabel = "algorithm x env (in the order listed)";
  plot::Series bars;
  bars.kind = plot::Series::Kind::Bars;
  int k = 0;
  for (const auto& [key, v] : by) {
    double mean = 0, sq = 0;
    for (double x : v) mean += x / double(v.size());
    for (double x : v) sq += (x - mean) * (x - mean);
    const double sd = v.size() > 1 ? std::sqrt(sq / double(v.size() - 1)) : 0;
    std::printf("%-24s %-12s %6zu %10.5f %10.5f\n", key.first.c_str(), key.second.c_str(), v.size(), mean, sd);
    bars.x.push_back(k);
    bars.y.push_back(mean);
    ++k;
  }
  if (!svg.empty()) {
    c.series.push_back(bars);
    plot::write_svg(c, svg);
    std::printf("wrote %s\n", svg.c_str());
  }
  return 0;
}

int trajectories(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi analyze trajectories: name a run folder");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()), {"seed", "out", "steps"}, {"snapshot"},
                  "fdpi analyze trajectories");
  LoadedRun run;
  load_learner(run, dir, "fdpi analyze trajectories", args.has("snapshot"));
  if (!run.algo->has_dual())
    throw UsageError("fdpi analyze trajectories: " + run.info.algo + " has no dual policy (SAC-FDPI)");
  const uint64_t seed = args.seed("seed", 0);
  const int max_steps = int(args.integer("steps", run.spec->max_steps, 1, 1000000));
  const std::string out = args.str("out", (dir / "analysis" / "trajectories.svg").string());
  fs::create_directories(fs::path(out).parent_path());
  const int od = run.spec->obs_dim, ad = run.spec->act_dim;
  rl::nn::Mat<float> X(1, od), Z = rl::nn::Mat<float>::Zero(1, ad), U(1, ad), Ud(1, ad);
  float rp = 0, rd = 0;
  std::vector<float> obs(od), a(ad);
  std::unique_ptr<sim::render::Trace> trace;
  double cost[2] = {0, 0};
  for (int which = 0; which < 2; ++which) {  // 0: primal, 1: dual; the same start state
    auto env = sim::make_env(run.info.env);
    auto* nav = dynamic_cast<sim::nav::NavEnv*>(env.get());
    if (!nav) throw UsageError("fdpi analyze trajectories: draws navigation envs only");
    env->seed(sim::derive_seed(seed, 999));
    env->reset(obs.data());
    if (which == 0) trace = std::make_unique<sim::render::Trace>(sim::render::begin_trace(*nav));
    std::vector<sim::render::Trace::Point> path;
    for (int t = 0; t < max_steps; ++t) {
      std::copy(obs.begin(), obs.end(), X.data());
      run.algo->act_pair(X, Z, U, Ud, &rp, &rd);  // zero noise: the two policies' means
      rl::to_env_action(*run.spec, (which == 0 ? U : Ud).data(), a.data());
      const sim::StepResult r = env->step(a.data(), obs.data());
      cost[which] += r.cost;
      if (which == 0) sim::render::record_step(*trace, *nav, r.cost, r.goal_met);
      else path.push_back({nav->robot().pos(), r.cost});
      if (r.terminated || r.truncated) break;
    }
    if (which == 0) sim::render::end_trace(*trace, *nav);
    else trace->extra_paths.push_back(path);
  }
  trace->title = run.info.algo + " on " + run.info.env + ": primal (coloured by cost) and dual (grey) from one start";
  sim::render::write_trace(*trace, out);
  std::printf("primal episode cost %.0f, dual episode cost %.0f; wrote %s\n", cost[0], cost[1], out.c_str());
  return 0;
}

}  // namespace analyze

int cmd_analyze(const std::vector<std::string>& argv) {
  const std::string usage =
      "fdpi analyze random-walk | feasibility RUN_DIR | violation RUN_DIR... | trajectories RUN_DIR | g-fit RUN_DIR | cost-fit RUN_DIR | paradox RUN_DIR...";
  if (argv.empty()) throw UsageError("fdpi analyze: name an instrument (" + usage + ")");
  const std::string what = argv[0];
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (what == "random-walk") return analyze::random_walk(rest);
  if (what == "feasibility") return analyze::feasibility(rest);
  if (what == "violation") return analyze::violation(rest);
  if (what == "trajectories") return analyze::trajectories(rest);
  if (what == "g-fit") return analyze::g_fit(rest);
  if (what == "paradox") return analyze::paradox(rest);
  if (what == "cost-fit") return analyze::cost_fit(rest);
  throw UsageError("fdpi analyze: unknown instrument '" + what + "' (" + usage + ")");
}

}  // namespace fdpi::suite
