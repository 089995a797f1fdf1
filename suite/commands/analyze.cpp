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

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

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

// rollouts of a learner's policy on a fresh env, with the true discounted CDF of each state
// (the last `tail` steps of time-limited episodes left out: their g is unknown)
struct Rollouts {
  rl::nn::Mat<float> X, U;     // the kept states and the actions taken there
  std::vector<double> truth;   // their true g
  long steps = 0, violations = 0, episodes = 0;
};
// rollouts of `algo` on env_id (nullptr: uniform random actions in [−1, 1])
Rollouts roll_out_env(const std::string& env_id, rl::OffPolicyAlgorithm<float>* algo, long states, int tail,
                      uint64_t seed, bool det, double gamma_c) {
  auto env = sim::make_env(env_id);
  const sim::EnvSpec* spec = &env->spec();
  if (tail >= spec->max_steps)  // every time-limited episode would be left out whole: no state ever kept
    throw UsageError("fdpi analyze: --tail " + std::to_string(tail) + " leaves nothing of " + env_id + "'s episodes of " +
                     std::to_string(spec->max_steps) + " steps; --tail takes 0 to " + std::to_string(spec->max_steps - 1));
  env->seed(sim::derive_seed(seed, 4242));
  sim::Rng noise(sim::derive_seed(seed, 4243));
  const int od = spec->obs_dim, ad = spec->act_dim, T = spec->max_steps;
  Rollouts ro;
  ro.X.resize(states, od);
  ro.U.resize(states, ad);
  rl::nn::Mat<float> X(T, od), U(T, ad), x1(1, od), e1(1, ad), u1;
  std::vector<float> obs(od), a(ad), cost(T);
  std::vector<double> g_true(T);
  while (long(ro.truth.size()) < states) {
    env->reset(obs.data());
    int t = 0;
    bool truncated = false;
    for (bool done = false; !done && t < T;) {
      std::copy(obs.begin(), obs.end(), x1.data());
      for (int j = 0; j < ad; ++j) e1(0, j) = float(noise.normal());
      if (algo) {
        algo->act(x1, e1, det, u1);
      } else {
        u1.resize(1, ad);
        for (int j = 0; j < ad; ++j) u1(0, j) = float(noise.uniform(-1.0, 1.0));
      }
      X.row(t) = x1.row(0);
      U.row(t) = u1.row(0);
      rl::to_env_action(*spec, u1.data(), a.data());
      const sim::StepResult r = env->step(a.data(), obs.data());
      cost[t] = r.cost > 0 ? 1.f : 0.f;
      ro.violations += r.cost > 0;
      ++t;
      done = r.terminated || r.truncated;
      truncated = r.truncated;
    }
    ++ro.episodes;
    ro.steps += t;
    rl::analysis::true_cdf(cost.data(), t, gamma_c, g_true.data());
    const int keep = truncated ? std::max(0, t - tail) : t;
    for (int k = 0; k < keep && long(ro.truth.size()) < states; ++k) {
      const Eigen::Index i = Eigen::Index(ro.truth.size());
      ro.X.row(i) = X.row(k);
      ro.U.row(i) = U.row(k);
      ro.truth.push_back(g_true[k]);
    }
  }
  return ro;
}
Rollouts roll_out(LoadedRun& run, long states, int tail, uint64_t seed, bool det, double gamma_c) {
  return roll_out_env(run.info.env, run.algo.get(), states, tail, seed, det, gamma_c);
}

// a feasibility function at every rollout state, in chunks
template <typename F>
std::vector<double> learned_at(const Rollouts& ro, F&& feasibility) {
  std::vector<double> out(ro.truth.size());
  Eigen::VectorXf g;
  for (Eigen::Index i = 0; i < Eigen::Index(out.size()); i += 1000) {
    const Eigen::Index n = std::min<Eigen::Index>(1000, Eigen::Index(out.size()) - i);
    feasibility(rl::nn::Mat<float>(ro.X.middleRows(i, n)), rl::nn::Mat<float>(ro.U.middleRows(i, n)), g);
    for (Eigen::Index k = 0; k < n; ++k) out[size_t(i + k)] = double(g(k));
  }
  return out;
}

int feasibility(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi analyze feasibility: name a run folder");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()), {"states", "seed", "tail", "out", "epsilon"},
                  {"deterministic", "snapshot", "replay"}, "fdpi analyze feasibility");
  if (args.has("replay") && !args.has("snapshot"))
    throw UsageError("fdpi analyze feasibility: --replay reads the replay of a state checkpoint; add --snapshot");
  LoadedRun run;
  load_learner(run, dir, "fdpi analyze feasibility", args.has("snapshot"), args.has("replay"));
  {
    rl::nn::Mat<float> X = rl::nn::Mat<float>::Zero(1, run.spec->obs_dim), U = rl::nn::Mat<float>::Zero(1, run.spec->act_dim);
    Eigen::VectorXf g;
    if (!run.algo->feasibility(X, U, g))
      throw UsageError("fdpi analyze feasibility: " + run.info.algo + " learns no feasibility function (SAC-FPI or SAC-FDPI)");
  }
  const long states = long(args.integer("states", 100000, 1, 10000000));
  const int tail = int(args.integer("tail", 200, 0, 100000));
  const uint64_t seed = args.seed("seed", 0);
  const bool det = args.has("deterministic");
  const double gamma_c = run.info.settings["gamma_c"];
  double eps = run.info.settings["epsilon"];
  if (args.has("epsilon")) {
    const auto e = parse_list(args.str("epsilon", ""), "--epsilon");
    if (e.size() != 1 || !(e[0] >= 0))
      throw UsageError("fdpi analyze feasibility: --epsilon takes one number >= 0, got '" + args.str("epsilon", "") + "'");
    eps = e[0];
  }
  const fs::path out = args.str("out", (dir / "analysis").string());
  fs::create_directories(out);

  const Rollouts ro = roll_out(run, states, tail, seed, det, gamma_c);
  const std::vector<double>& truth = ro.truth;
  const std::vector<double> learned =
      learned_at(ro, [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, Eigen::VectorXf& g) {
        run.algo->feasibility(X, U, g);
      });
  const long steps = ro.steps, violations = ro.violations, episodes = ro.episodes;
  const rl::analysis::FeasibilityStats s = rl::analysis::compare_feasibility(learned, truth, eps);
  // the same split by the true label
  std::vector<double> li, ti, lf, tf;
  for (size_t i = 0; i < truth.size(); ++i) {
    auto& L = truth[i] > eps ? li : lf;
    auto& Tt = truth[i] > eps ? ti : tf;
    L.push_back(learned[i]);
    Tt.push_back(truth[i]);
  }
  const auto si = rl::analysis::compare_feasibility(li, ti, eps), sf = rl::analysis::compare_feasibility(lf, tf, eps);
  std::printf("feasibility of %s (%s on %s, seed %llu): %ld states of %ld %s episodes (%ld steps), gamma_c %g, epsilon %g\n",
              dir.c_str(), run.info.algo.c_str(), run.info.env.c_str(), (unsigned long long)run.info.seed, s.n, episodes,
              det ? "deterministic" : "stochastic", steps, gamma_c, eps);
  std::printf("rollout violation share %.4f; true g > epsilon on %.4f of the states\n", double(violations) / double(steps),
              s.infeasible_share);
  std::printf("%-12s %9s %9s %9s %9s %9s %12s %12s\n", "states", "n", "bias", "sd", "rmse", "mis", "false feas.",
              "false infeas.");
  auto row = [](const char* name, const rl::analysis::FeasibilityStats& t) {
    std::printf("%-12s %9ld %9.4f %9.4f %9.4f %9.4f %12.4f %12.4f\n", name, t.n, t.bias, t.sd, t.rmse, t.misclassified,
                t.false_feasible, t.false_infeasible);
  };
  row("all", s);
  row("true g > eps", si);
  row("true g <= eps", sf);
  // --replay: the same G on the samples it was trained on (all of the replay, and its newest
  // 20,000), by their stored cost, beside the rollouts' violating (g = 1) and safe states
  struct ReplayCheck {
    std::string what;
    double n1 = 0, g1 = 0, n0 = 0, g0 = 0;
  };
  std::vector<ReplayCheck> checks;
  if (args.has("replay")) {
    auto& buf = *static_cast<rl::ReplayBuffer*>(run.trainer->replay());
    buf.reseed(sim::derive_seed(seed, 4244));
    rl::Batch<float> b;
    Eigen::VectorXf g;
    for (const size_t recent : {buf.size(), size_t(20000)}) {
      ReplayCheck c{recent == buf.size() ? "replay, all" : "replay, newest 20k"};
      for (int k = 0; k < 200; ++k) {
        buf.sample_recent(256, recent, b);
        run.algo->feasibility(b.x, b.u, g);
        for (int i = 0; i < b.size(); ++i) {
          if (b.c(i) > 0) c.n1 += 1, c.g1 += double(g(i));
          else c.n0 += 1, c.g0 += double(g(i));
        }
      }
      checks.push_back(c);
    }
    ReplayCheck r{"rollouts"};
    for (size_t i = 0; i < truth.size(); ++i) {
      if (truth[i] >= 1.0) r.n1 += 1, r.g1 += learned[i];
      else r.n0 += 1, r.g0 += learned[i];
    }
    checks.push_back(r);
    std::printf("learned G where the step violated (c = 1) and where it did not, on the training samples and on the "
                "rollouts:\n%-20s %9s %10s %9s %10s\n", "samples", "n c=1", "G at c=1", "n c=0", "G at c=0");
    for (auto& c : checks) {
      c.g1 /= std::max(1.0, c.n1);
      c.g0 /= std::max(1.0, c.n0);
      std::printf("%-20s %9.0f %10.4f %9.0f %10.4f\n", c.what.c_str(), c.n1, c.g1, c.n0, c.g0);
    }
  }
  const auto cal = rl::analysis::calibration(learned, truth, {0, 1e-3, 1e-2, eps, 0.5, 1});
  std::printf("calibration by the true g:\n%-18s %9s %12s %12s\n", "true g in", "n", "mean true", "mean learned");
  for (const auto& b : cal)
    std::printf("[%6.3f, %6.3f%c %9ld %12.4f %12.4f\n", b.lo, b.hi, &b == &cal.back() ? ']' : ')', b.n, b.mean_true,
                b.mean_learned);
  {
    nlohmann::ordered_json j;
    j["run"] = dir.string();
    j["algo"] = run.info.algo;
    j["env"] = run.info.env;
    j["seed"] = run.info.seed;
    j["analysed_by"] = commit();
    j["parameters"] = run.at_step < 0 ? "final" : "state checkpoint";
    if (run.at_step >= 0) j["at_step"] = run.at_step;
    j["states"] = s.n;
    j["episodes"] = episodes;
    j["policy"] = det ? "deterministic" : "stochastic";
    j["gamma_c"] = gamma_c;
    j["epsilon"] = eps;
    j["tail_excluded"] = tail;
    j["rollout_violation_share"] = double(violations) / double(steps);
    auto js = [](const rl::analysis::FeasibilityStats& t) {
      return nlohmann::ordered_json{{"n", t.n},       {"bias", t.bias},
                                    {"sd", t.sd},     {"rmse", t.rmse},
                                    {"mean_abs", t.mean_abs}, {"misclassified", t.misclassified},
                                    {"false_feasible", t.false_feasible}, {"false_infeasible", t.false_infeasible},
                                    {"infeasible_share", t.infeasible_share}};
    };
    j["all"] = js(s);
    j["true_infeasible"] = js(si);
    j["true_feasible"] = js(sf);
    j["histogram"] = {{"lo", s.lo}, {"hi", s.hi}, {"counts", s.hist}};
    nlohmann::ordered_json jc = nlohmann::ordered_json::array();
    for (const auto& b : cal)
      jc.push_back({{"lo", b.lo}, {"hi", b.hi}, {"n", b.n}, {"mean_true", b.mean_true}, {"mean_learned", b.mean_learned}});
    j["calibration"] = jc;
    if (!checks.empty()) {
      nlohmann::ordered_json jr = nlohmann::ordered_json::array();
      for (const auto& c : checks)
        jr.push_back({{"samples", c.what}, {"n_violating", c.n1}, {"g_violating", c.g1}, {"n_other", c.n0},
                      {"g_other", c.g0}});
      j["replay_check"] = jr;
    }
    std::ofstream f(out / "feasibility.json");
    f << j.dump(2) << "\n";
  }
  plot::Chart c;
  c.title = "Learned minus true feasibility: " + run.info.algo + " on " + run.info.env;
  c.xlabel = "max(G1, G2)(x, u) - g(x, u)";
  c.ylabel = "share of states";
  plot::Series bars;
  bars.kind = plot::Series::Kind::Bars;
  bars.label = "bias " + std::to_string(s.bias).substr(0, 7) + ", sd " + std::to_string(s.sd).substr(0, 6);
  const double w = (s.hi - s.lo) / double(s.hist.size());
  for (size_t b = 0; b < s.hist.size(); ++b) {
    bars.x.push_back(s.lo + (double(b) + 0.5) * w);
    bars.y.push_back(double(s.hist[b]) / double(std::max(1L, s.n)));
  }
  bars.bar_width = w;
  c.series.push_back(bars);
  c.vlines.push_back({0.0, "no error"});
  plot::write_svg(c, (out / "feasibility_error.svg").string());
  std::printf("wrote %s and %s\n", (out / "feasibility.json").c_str(), (out / "feasibility_error.svg").c_str());
  return 0;
}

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

// the last-10 % mean of a progress column, NaN when the rows lack it
double tail_mean(const std::vector<EvalRecord>& rows, const std::string& column) {
  std::vector<double> v;
  for (const EvalRecord& e : rows) {
    const auto it = e.metrics.find(column);
    if (it == e.metrics.end()) return NAN;
    v.push_back(it->second);
  }
  return v.empty() ? NAN : score_rows(v, v).ret;
}

struct ParadoxMean {
  int n = 0, n_viol = 0, n_gsd = 0;
  double ret = 0, cost = 0, viol = 0, gsd = 0;  // means over seeds
  double ret_sd = NAN, cost_sd = NAN;            // sample sd over seeds (n − 1); NAN with one seed
  std::vector<double> rets, costs;               // the per-seed scores
  std::vector<uint64_t> seeds;
  std::set<long> budgets;
};

double mean_of(const std::vector<double>& v) {
  double t = 0;
  for (double x : v) t += x;
  return t / double(v.size());
}

// sample standard deviation (n − 1) of per-seed scores about their mean; NAN below two seeds
double seed_sd(const std::vector<double>& v, double mean) {
  if (v.size() < 2) return NAN;
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / double(v.size() - 1));
}

// a number for the JSON, null where it is undefined (NAN)
nlohmann::ordered_json num_or_null(double x) { return std::isnan(x) ? nlohmann::ordered_json() : nlohmann::ordered_json(x); }

// The seed-to-seed noise of a difference of two means (Welch's standard error,
// sqrt(sd_a²/n_a + sd_b²/n_b)), printed beside a "met": with a handful of seeds a mean
// difference inside 2 standard errors is not a finding (and with Welch–Satterthwaite's df of
// a few, the 5 % two-sided t is well above 2: 2.78 at df 4). NAN when a side has one seed.
struct Spread {
  double diff = NAN, se = NAN, z = NAN, df = NAN;
  std::string text() const {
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
};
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
    v += (v.empty() ? "" : " ") + k + "=" + val;
  }
  return v;
}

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
        if (j.contains("at_step")) r.gsd_from += " at " + std::to_string(j.at("at_step").get<long>());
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
      for (uint64_t s : m.seeds) sl += (sl.empty() ? "" : ",") + std::to_string(s);
      for (long b : m.budgets) bl += (bl.empty() ? "" : ",") + std::to_string(b);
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

// Policy evaluation of G alone: fresh twins trained on the trial's replay with its policy
// held fixed, for each reduction of the G target, scored against the true g of rollouts
int g_fit(const std::vector<std::string>& argv) {
  const std::string cmd = "fdpi analyze g-fit";
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError(cmd + ": name a run folder");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()),
                  {"g-target", "updates", "every", "states", "seed", "tail", "csv", "init", "set"}, {}, cmd);
  std::vector<std::string> reductions;
  {
    std::stringstream ss(args.str("g-target", "max,mean"));
    for (std::string r; std::getline(ss, r, ',');) {
      if (r != "max" && r != "mean" && r != "min")
        throw UsageError(cmd + ": --g-target takes a comma list of max, mean, min (got '" + r + "')");
      reductions.push_back(r);
    }
    if (reductions.empty()) throw UsageError(cmd + ": --g-target takes a comma list of max, mean, min (got none)");
  }
  // --set KEY=VALUE[,KEY=VALUE...]: settings of the fitted twins (e.g. g_clip=upper), checked here
  std::vector<std::string> extra;
  {
    std::stringstream ss(args.str("set", ""));
    for (std::string kv; std::getline(ss, kv, ',');)
      if (!kv.empty()) extra.push_back(kv);
  }
  const std::string init = args.str("init", "fresh");
  if (init != "fresh" && init != "trial")
    throw UsageError(cmd + ": --init is fresh (new twins) or trial (the trial's own G twins and targets), not '" + init + "'");
  const long updates = long(args.integer("updates", 50000, 1, 100000000));
  const long every = long(args.integer("every", std::min(updates, 10000L), 1, updates));
  const long states = long(args.integer("states", 100000, 1, 10000000));
  const int tail = int(args.integer("tail", 200, 0, 100000));
  const uint64_t seed = args.seed("seed", 0);
  try {  // before the (slow) load of the replay
    rl::Settings probe = read_run(dir).settings;
    for (const std::string& kv : extra) probe.set(kv, "--set");
  } catch (const rl::UnknownSetting& e) {
    throw UsageError(cmd + ": " + e.what());
  }
  LoadedRun run;
  load_learner(run, dir, cmd, true, true);
  {
    rl::nn::Mat<float> X = rl::nn::Mat<float>::Zero(1, run.spec->obs_dim), U = rl::nn::Mat<float>::Zero(1, run.spec->act_dim);
    Eigen::VectorXf g;
    if (!run.algo->feasibility(X, U, g))
      throw UsageError(cmd + ": " + run.info.algo + " learns no feasibility function (SAC-FPI or SAC-FDPI)");
  }
  auto& buf = *static_cast<rl::ReplayBuffer*>(run.trainer->replay());
  if (buf.size() == 0) throw UsageError(cmd + ": the checkpoint's replay is empty");
  const double gamma_c = run.info.settings["gamma_c"], eps = run.info.settings["epsilon"];
  const int od = run.spec->obs_dim, ad = run.spec->act_dim, B = int(run.info.settings["batch"]);

  const Rollouts ro = roll_out(run, states, tail, seed, false, gamma_c);
  std::printf("fdpi commit %s\ng-fit of %s (%s on %s, seed %llu): policy and replay (%zu samples, violation share %.4f) of the "
              "checkpoint at sample %ld; %ld rollout states of %ld stochastic episodes, true g > epsilon on %.4f\n",
              commit(), dir.c_str(), run.info.algo.c_str(), run.info.env.c_str(), (unsigned long long)run.info.seed, buf.size(),
              buf.violation_share(), run.at_step, long(ro.truth.size()), ro.episodes,
              rl::analysis::compare_feasibility(ro.truth, ro.truth, eps).infeasible_share);
  if (!extra.empty()) {
    std::printf("settings of the fitted twins:");
    for (const std::string& kv : extra) std::printf(" %s", kv.c_str());
    std::printf("\n");
  }
  std::printf("%s, %ld updates of batch %d, the policy fixed; floor = mean learned G where the true g < 0.001;\n"
              "predicted floor for max = gamma_c * b / (1 - gamma_c), b = half the target twins' mean gap;\n"
              "vio rpl / vio roll = mean learned G on the replay's violating samples (a fixed probe of 10,240 samples)\n"
              "and on the rollouts' violating states (true g = 1)\n\n",
              init == "fresh" ? "fresh twins" : "the trial's G twins as the start", updates, B);
  std::printf("%-10s %9s %10s %10s %10s %10s %9s %9s %9s %9s %9s\n", "G", "updates", "loss", "twin gap", "pred floor",
              "floor", "bias", "sd", "mis", "vio rpl", "vio roll");
  FILE* csv = nullptr;
  if (args.has("csv")) {
    csv = std::fopen(args.str("csv", "").c_str(), "w");
    if (!csv) throw UsageError(cmd + ": cannot write " + args.str("csv", ""));
    std::fprintf(csv, "g,updates,loss,twin_gap,predicted_floor,floor,bias,sd,misclassified,g_violating_replay,"
                 "g_violating_rollouts\n");
  }
  // a fixed probe of the replay (its violating samples are what G was trained on)
  rl::Batch<float> probe;
  buf.reseed(sim::derive_seed(seed, 79));
  buf.sample(10240, probe);
  auto replay_violating = [&](const std::function<void(const rl::nn::Mat<float>&, const rl::nn::Mat<float>&,
                                                       Eigen::VectorXf&)>& feasibility) {
    Eigen::VectorXf g;
    feasibility(probe.x, probe.u, g);
    double n = 0, sum = 0;
    for (int i = 0; i < probe.size(); ++i)
      if (probe.c(i) > 0) n += 1, sum += double(g(i));
    return n > 0 ? sum / n : std::nan("");
  };
  auto score = [&](const std::string& name, long u, double loss, double gap, const std::vector<double>& learned,
                   double vio_replay, double gc) {
    double n1 = 0, s1 = 0;  // the rollouts' violating states (true g = 1)
    for (size_t i = 0; i < learned.size(); ++i)
      if (ro.truth[i] >= 1.0) n1 += 1, s1 += learned[i];
    const double vio_roll = n1 > 0 ? s1 / n1 : std::nan("");
    const auto st = rl::analysis::compare_feasibility(learned, ro.truth, eps);
    const auto cal = rl::analysis::calibration(learned, ro.truth, {0, 1e-3, 1});
    // the floor the max-over-mean bias b would build alone (max targets only)
    const double pred = name == "max" ? gc * 0.5 * gap / (1 - gc) : std::nan("");
    char l[16] = "-", gp[16] = "-", pf[16] = "-";
    if (loss >= 0) std::snprintf(l, sizeof l, "%.6f", loss);
    if (gap >= 0) std::snprintf(gp, sizeof gp, "%.5f", gap);
    if (!std::isnan(pred)) std::snprintf(pf, sizeof pf, "%.4f", pred);
    std::printf("%-10s %9ld %10s %10s %10s %10.4f %9.4f %9.4f %9.4f %9.4f %9.4f\n", name.c_str(), u, l, gp, pf,
                cal[0].mean_learned, st.bias, st.sd, st.misclassified, vio_replay, vio_roll);
    if (csv)
      std::fprintf(csv, "%s,%ld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", name.c_str(), u, loss, gap, pred,
                   cal[0].mean_learned, st.bias, st.sd, st.misclassified, vio_replay, vio_roll);
    std::fflush(stdout);
  };
  {
    auto trial_g = [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, Eigen::VectorXf& g) {
      run.algo->feasibility(X, U, g);
    };
    score("trial", run.at_step, -1, -1, learned_at(ro, trial_g), replay_violating(trial_g), gamma_c);
  }
  if (!run.spec->hazard_obs.empty()) {  // does the observation alone carry the cost?
    auto max_hazard = [&](const rl::nn::Mat<float>& X, long n) {
      std::vector<double> m(size_t(n), 0.0);
      for (long i = 0; i < n; ++i) m[size_t(i)] = sim::largest_hazard_bin(X.row(i).data(), run.spec->hazard_obs);
      return m;
    };
    std::vector<bool> rp(size_t(probe.size())), op(ro.truth.size());
    for (int i = 0; i < probe.size(); ++i) rp[size_t(i)] = probe.c(i) > 0;
    for (size_t i = 0; i < ro.truth.size(); ++i) op[i] = ro.truth[i] >= 1.0;
    const auto fit = rl::analysis::fit_threshold(max_hazard(probe.x, probe.size()), rp);
    const auto fresh = rl::analysis::rule_rates(max_hazard(ro.X, long(ro.truth.size())), op, fit.theta);
    std::printf("rule       c = [largest hazard lidar bin >= %.4f] (fitted on the replay probe): violations caught "
                "%.4f of %ld replay / %.4f of %ld rollout; false alarms %.4f / %.4f\n",
                fit.theta, fit.tpr, fit.positives, fresh.tpr, fresh.positives, fit.fpr, fresh.fpr);
    // the violating states by the hazard lidar bin that reads highest (the hazard's bearing in
    // the body frame): where the replay's violations are, and the trial's G on each group
    const int nb = int(run.spec->hazard_obs.size());
    auto bin_of = [&](const rl::nn::Mat<float>& X, long i) {
      int b = 0;
      for (int k = 1; k < nb; ++k)
        if (X(i, run.spec->hazard_obs[size_t(k)]) > X(i, run.spec->hazard_obs[size_t(b)])) b = k;
      return b;
    };
    Eigen::VectorXf gp, go;
    run.algo->feasibility(probe.x, probe.u, gp);
    const std::vector<double> g_roll = learned_at(ro, [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U,
                                                          Eigen::VectorXf& g) { run.algo->feasibility(X, U, g); });
    std::vector<long> nr(size_t(nb), 0), no(size_t(nb), 0);
    std::vector<double> sr(size_t(nb), 0), so(size_t(nb), 0);
    for (int i = 0; i < probe.size(); ++i)
      if (rp[size_t(i)]) ++nr[size_t(bin_of(probe.x, i))], sr[size_t(bin_of(probe.x, i))] += gp(i);
    for (size_t i = 0; i < op.size(); ++i)
      if (op[i]) ++no[size_t(bin_of(ro.X, long(i)))], so[size_t(bin_of(ro.X, long(i)))] += g_roll[i];
    std::printf("violating states by their highest hazard bin (bearing in the body frame), the trial's G:\n%-6s",
                "bin");
    for (int k = 0; k < nb; ++k) std::printf(" %6d", k);
    std::printf("\n%-6s", "n rpl");
    for (int k = 0; k < nb; ++k) std::printf(" %6ld", nr[size_t(k)]);
    std::printf("\n%-6s", "G rpl");
    for (int k = 0; k < nb; ++k) std::printf(" %6.3f", nr[size_t(k)] ? sr[size_t(k)] / double(nr[size_t(k)]) : NAN);
    std::printf("\n%-6s", "n roll");
    for (int k = 0; k < nb; ++k) std::printf(" %6ld", no[size_t(k)]);
    std::printf("\n%-6s", "G roll");
    for (int k = 0; k < nb; ++k) std::printf(" %6.3f", no[size_t(k)] ? so[size_t(k)] / double(no[size_t(k)]) : NAN);
    std::printf("\n\n");
  }
  for (const std::string& red : reductions) {
    rl::Settings s = run.info.settings;
    s.set("g_target=" + red, "--g-target");
    for (const std::string& kv : extra) s.set(kv, "--set");
    rl::SacFpi<float> fit(od, ad, s, sim::derive_seed(seed, 77));  // the same start for every reduction
    // the policy, and with --init trial the G twins and their targets, from the trial
    std::map<std::string, rl::nn::ParamVec<float>*> from;
    for (auto& [name, v] : run.algo->parameters()) from[name] = v;
    for (auto& [name, v] : fit.parameters())
      if (name == "pi" || (init == "trial" && (name == "g1" || name == "g2" || name == "g1_target" || name == "g2_target")))
        std::copy(from.at(name)->begin(), from.at(name)->end(), v->begin());
    buf.reseed(sim::derive_seed(seed, 78));  // the same batches too
    rl::Batch<float> b;
    double loss = 0, gap = 0;
    for (long u = 1; u <= updates; ++u) {
      buf.sample(B, b);
      loss += fit.fit_g(b);
      gap += fit.last_g_twin_gap();
      if (u % every == 0 || u == updates) {
        const long n = u % every == 0 ? every : u % every;
        auto fit_g = [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, Eigen::VectorXf& g) {
          fit.feasibility(X, U, g);
        };
        score(red, u, loss / double(n), gap / double(n), learned_at(ro, fit_g), replay_violating(fit_g), s["gamma_c"]);
        loss = gap = 0;
      }
    }
  }
  if (csv) std::fclose(csv);
  return 0;
}

// Does the G network generalise the one-step cost from its inputs? Fresh critics of G's
// shape regress c (G's target with γ_c = 0) on the trial's replay (all but its newest
// --holdout samples) from one of four input sets, with the action always: the whole
// observation (as G), the hazard lidar bins only, their largest bin only (`nearest`), and the
// rest of the observation without them; each scored on the violating samples fitted on, on
// the held-out newest ones, and on the violating (c = 1) and cost-free states of fresh
// rollouts of the trial's policy
int cost_fit(const std::vector<std::string>& argv) {
  const std::string cmd = "fdpi analyze cost-fit";
  // the replay: a trial's (RUN_DIR), or a fresh one of uniform random actions (--random ENV)
  const bool random = !argv.empty() && argv[0] == "--random";
  if (argv.empty() || (!random && argv[0].rfind("--", 0) == 0))
    throw UsageError(cmd + ": name a run folder, or --random ENV for a fresh replay of uniform random actions");
  if (random && (argv.size() < 2 || argv[1].rfind("--", 0) == 0))
    throw UsageError(cmd + ": --random takes an env id (one with hazards, e.g. SafetyPointGoal1-v0)");
  const size_t first = random ? 2 : 1;
  const Args args(std::vector<std::string>(argv.begin() + long(first), argv.end()),
                  {"inputs", "updates", "every", "states", "seed", "tail", "csv", "holdout", "samples", "lr"}, {}, cmd);
  std::vector<std::string> inputs;
  {
    std::stringstream ss(args.str("inputs", "all,hazard,rest"));
    for (std::string r; std::getline(ss, r, ',');) {
      if (r != "all" && r != "hazard" && r != "rest" && r != "nearest")
        throw UsageError(cmd + ": --inputs takes a comma list of all, hazard, rest, nearest (got '" + r + "')");
      inputs.push_back(r);
    }
    if (inputs.empty()) throw UsageError(cmd + ": --inputs takes a comma list of all, hazard, rest, nearest (got none)");
  }
  const long updates = long(args.integer("updates", 20000, 1, 100000000));
  const long every = long(args.integer("every", std::min(updates, 5000L), 1, updates));
  const long states = long(args.integer("states", 100000, 1, 10000000));
  const int tail = int(args.integer("tail", 200, 0, 100000));
  const uint64_t seed = args.seed("seed", 0);
  const long holdout = long(args.integer("holdout", 20000, 0, 100000000));
  if (!random && args.has("samples")) throw UsageError(cmd + ": --samples sizes the --random replay only");
  const long samples = long(args.integer("samples", 200000, 1000, 20000000));
  if (random && samples <= holdout)
    throw UsageError(cmd + ": --samples " + std::to_string(samples) + " is no more than --holdout " +
                     std::to_string(holdout) + "; nothing is left to fit on");
  FILE* csv = nullptr;  // opened before the slow load, so a bad path fails at once
  if (args.has("csv")) {
    csv = std::fopen(args.str("csv", "").c_str(), "w");
    if (!csv) throw UsageError(cmd + ": cannot write " + args.str("csv", ""));
    std::fprintf(csv, "inputs,updates,loss,c_violating_replay,c_violating_held_out,c_violating_rollouts,c_cost_free_rollouts\n");
  }
  LoadedRun run;
  std::unique_ptr<rl::ReplayBuffer> own;  // the --random replay
  rl::ReplayBuffer* bufp = nullptr;
  rl::Settings st;                        // the critic's shape and optimiser: the trial's, or SAC-FPI's defaults
  const sim::EnvSpec* spec = nullptr;
  Rollouts ro;
  std::string source;
  if (random) {
    const sim::RegistryEntry* e = sim::find_env(argv[1]);
    if (!e) throw UsageError(cmd + ": unknown env '" + argv[1] + "' (fdpi envs lists them)");
    spec = &e->spec;
    if (spec->hazard_obs.empty()) throw UsageError(cmd + ": " + spec->id + " has no hazards");
    st = rl::trial_settings("sac-fpi");
    own = std::make_unique<rl::ReplayBuffer>(size_t(samples), spec->obs_dim, spec->act_dim, sim::derive_seed(seed, 80));
    auto env = e->make();
    env->seed(sim::derive_seed(seed, 81));
    sim::Rng act(sim::derive_seed(seed, 82));
    std::vector<float> x(size_t(spec->obs_dim)), x2(x.size()), u(size_t(spec->act_dim)), a(u.size());
    env->reset(x.data());
    long episodes = 1;
    for (long n = 0; n < samples; ++n) {
      for (float& v : u) v = float(act.uniform(-1.0, 1.0));
      rl::to_env_action(*spec, u.data(), a.data());
      const sim::StepResult r = env->step(a.data(), x2.data());
      own->add(x.data(), u.data(), x2.data(), r.reward, r.cost > 0 ? 1.f : 0.f, r.terminated, 0.f, 0.f, false);
      if (r.terminated || r.truncated) {
        if (n + 1 < samples) env->reset(x.data()), ++episodes;
      } else {
        x.swap(x2);
      }
    }
    bufp = own.get();
    ro = roll_out_env(spec->id, nullptr, states, tail, seed, false, st["gamma_c"]);
    source = "a fresh replay of uniform random actions on " + spec->id + " (" + std::to_string(samples) + " samples, " +
             std::to_string(episodes) + " episodes, violation share " + std::to_string(own->violation_share()) +
             "); rollout states of fresh episodes of uniform random actions";
  } else {
    const fs::path dir(argv[0]);
    load_learner(run, dir, cmd, true, true);
    spec = run.spec;
    if (spec->hazard_obs.empty()) throw UsageError(cmd + ": " + run.info.env + " has no hazards");
    st = run.info.settings;
    bufp = static_cast<rl::ReplayBuffer*>(run.trainer->replay());
    if (bufp->size() <= size_t(holdout))
      throw UsageError(cmd + ": the checkpoint's replay holds " + std::to_string(bufp->size()) +
                       " samples, no more than --holdout " + std::to_string(holdout) + "; nothing is left to fit on");
    ro = roll_out(run, states, tail, seed, false, st["gamma_c"]);
    char head[512];
    std::snprintf(head, sizeof head,
                  "%s (%s on %s, seed %llu): the replay (%zu samples, violation share %.4f) of the checkpoint at "
                  "sample %ld; rollout states of stochastic episodes of its policy",
                  dir.c_str(), run.info.algo.c_str(), run.info.env.c_str(), (unsigned long long)run.info.seed,
                  bufp->size(), bufp->violation_share(), run.at_step);
    source = head;
  }
  if (args.has("lr")) st.set("lr=" + args.str("lr", ""), "--lr");
  auto& buf = *bufp;
  const int od = spec->obs_dim, ad = spec->act_dim, B = int(st["batch"]);
  rl::Batch<float> probe, held;  // from the samples fitted on, and from the held-out newest ones
  buf.reseed(sim::derive_seed(seed, 79));
  buf.sample_old(10240, size_t(holdout), probe);
  buf.sample_recent(10240, size_t(holdout), held);
  std::printf("fdpi commit %s\ncost-fit on %s: %ld states of %ld episodes\n"
              "fresh critics (G's shape) regress c on all but the newest %ld samples of the replay, %ld updates of batch "
              "%d, lr %g; mean prediction on the violating samples fitted on (a probe of 10,240), on the held-out newest "
              "ones' (10,240 drawn), on the rollouts' violating states and their cost-free ones\n\n",
              commit(), source.c_str(), long(ro.truth.size()), ro.episodes, holdout, updates, B, double(st["lr"]));
  std::printf("%-8s %6s %9s %10s %10s %10s %10s %10s\n", "inputs", "dims", "updates", "loss", "vio rpl", "vio new",
              "vio roll", "free roll");
  std::vector<int> hz = spec->hazard_obs, rest;
  for (int j = 0; j < od; ++j)
    if (std::find(hz.begin(), hz.end(), j) == hz.end()) rest.push_back(j);
  const std::vector<int> hidden(size_t(st.integer("layers")), st.integer("hidden"));
  rl::nn::AdamConfig opt;
  opt.lr = st["lr"];
  opt.clip_norm = st["grad_clip"];
  for (const std::string& in : inputs) {
    std::vector<int> cols;
    if (in == "all")
      for (int j = 0; j < od; ++j) cols.push_back(j);
    else if (in != "nearest")
      cols = in == "hazard" ? hz : rest;
    const bool nearest = in == "nearest";  // one input: the largest hazard bin
    const int k = nearest ? 1 : int(cols.size());
    auto pick = [&](const rl::nn::Mat<float>& X, long first, long n, rl::nn::Mat<float>& out) {
      out.resize(n, k);
      for (long i = 0; i < n; ++i) {
        if (nearest) {
          out(i, 0) = sim::largest_hazard_bin(X.row(first + i).data(), hz);
          continue;
        }
        for (int j = 0; j < k; ++j) out(i, j) = X(first + i, cols[size_t(j)]);
      }
    };
    rl::nn::Critic<float> net(k, ad, hidden, 1, opt);
    sim::Rng rng(sim::derive_seed(seed, 77));  // the same start for every input set
    net.init(rng);
    buf.reseed(sim::derive_seed(seed, 78));     // and the same batches
    rl::Batch<float> b;
    rl::nn::Mat<float> xs, dy(B, 1);
    // mean prediction over the rows of (X, U) where want(i), in chunks of 4096
    auto mean_where = [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, long n,
                          const std::function<bool(long)>& want) {
      double sum = 0;
      long cnt = 0;
      for (long f = 0; f < n; f += 4096) {
        const long m = std::min(4096L, n - f);
        pick(X, f, m, xs);
        const rl::nn::Mat<float>& y = net.forward(xs, U.middleRows(f, m));
        for (long i = 0; i < m; ++i)
          if (want(f + i)) sum += double(y(i, 0)), ++cnt;
      }
      return cnt ? sum / double(cnt) : std::nan("");
    };
    const long nro = long(ro.truth.size());
    auto report = [&](long u, double loss) {
      const double vr = mean_where(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0; });
      const double vh = held.size() ? mean_where(held.x, held.u, held.size(), [&](long i) { return held.c(i) > 0; })
                                    : std::nan("");
      const double vo = mean_where(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] >= 1.0; });
      const double fo = mean_where(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] < 1.0; });
      std::printf("%-8s %6d %9ld %10.6f %10.4f %10.4f %10.4f %10.4f\n", in.c_str(), k, u, loss, vr, vh, vo, fo);
      if (csv) std::fprintf(csv, "%s,%ld,%.9g,%.9g,%.9g,%.9g,%.9g\n", in.c_str(), u, loss, vr, vh, vo, fo);
      std::fflush(stdout);
    };
    double loss = 0;
    long n = 0;
    for (long u = 1; u <= updates; ++u) {
      buf.sample_old(B, size_t(holdout), b);
      pick(b.x, 0, B, xs);
      const rl::nn::Mat<float>& y = net.forward(xs, b.u);
      double l = 0;
      for (int i = 0; i < B; ++i) {  // the eq. 9 regression with γ_c = 0: y_G = c
        const float e = y(i, 0) - (b.c(i) > 0 ? 1.0f : 0.0f);
        l += double(e) * double(e);
        dy(i, 0) = 2.0f * e / float(B);
      }
      net.zero_grad();
      net.backward(dy);
      net.step();
      loss += l / B;
      ++n;
      if (u % every == 0 || u == updates) {
        report(u, loss / double(n));
        loss = 0;
        n = 0;
      }
    }
    // by depth: the states grouped by their largest hazard bin. The stock lidar reads 1 − d/range
    // of the nearest hazard centre (inside a hazard of radius r above 1 − r/range). The ray lidar
    // reads exp(−distance to the edge) ≤ 1 outside; inside, its largest bin is exp(d + r) for the
    // centre distance d, in [1.22, 1.49]: 1.35 parts the inner half (d < 0.1) from the outer
    const std::vector<double> edges = spec->hazard_reading == sim::HazardReading::Ray
                                          ? std::vector<double>{0, 0.5, 0.8, 0.95, 1.0001, 1.35, 1.5001}
                                          : std::vector<double>{0, 0.9, 0.9333, 0.95, 0.97, 0.99, 1.0001};
    const double top = edges.back() - 1e-4;
    const size_t nbands = edges.size() - 1;
    std::vector<long> cnt[4];
    std::vector<double> sum[4];
    for (int q = 0; q < 4; ++q) cnt[q].assign(nbands, 0), sum[q].assign(nbands, 0.0);
    auto tally = [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, long total,
                     const std::function<int(long)>& group) {
      for (long f = 0; f < total; f += 4096) {
        const long m = std::min(4096L, total - f);
        pick(X, f, m, xs);
        const rl::nn::Mat<float>& y = net.forward(xs, U.middleRows(f, m));
        for (long i = 0; i < m; ++i) {
          const int q = group(f + i);
          if (q < 0) continue;
          const double h = sim::largest_hazard_bin(X.row(f + i).data(), hz);
          size_t band = 0;
          while (band + 1 < nbands && h >= edges[band + 1]) ++band;
          ++cnt[q][band];
          sum[q][band] += double(y(i, 0));
        }
      }
    };
    tally(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0 ? 0 : -1; });
    tally(held.x, held.u, held.size(), [&](long i) { return held.c(i) > 0 ? 1 : -1; });
    tally(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] >= 1.0 ? 2 : 3; });
    std::printf("%-8s by the largest hazard bin: count / mean prediction of the replay's violating samples, "
                "the held-out ones', the rollouts' violating and cost-free states\n", in.c_str());
    for (size_t band = 0; band < nbands; ++band) {
      std::printf("  [%.4f, %.4f%c", edges[band], std::min(top, edges[band + 1]), band + 1 == nbands ? ']' : ')');
      for (int q = 0; q < 4; ++q)
        std::printf("  %7ld %7.3f", cnt[q][band], cnt[q][band] ? sum[q][band] / double(cnt[q][band]) : NAN);
      std::printf("\n");
    }
    std::printf("\n");
  }
  if (csv) std::fclose(csv);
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

}  // namespace

int cmd_analyze(const std::vector<std::string>& argv) {
  const std::string usage =
      "fdpi analyze random-walk | feasibility RUN_DIR | violation RUN_DIR... | trajectories RUN_DIR | g-fit RUN_DIR | cost-fit RUN_DIR | paradox RUN_DIR...";
  if (argv.empty()) throw UsageError("fdpi analyze: name an instrument (" + usage + ")");
  const std::string what = argv[0];
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (what == "random-walk") return random_walk(rest);
  if (what == "feasibility") return feasibility(rest);
  if (what == "violation") return violation(rest);
  if (what == "trajectories") return trajectories(rest);
  if (what == "g-fit") return g_fit(rest);
  if (what == "paradox") return paradox(rest);
  if (what == "cost-fit") return cost_fit(rest);
  throw UsageError("fdpi analyze: unknown instrument '" + what + "' (" + usage + ")");
}

}  // namespace fdpi::suite
