// fdpi analyze feasibility RUN_DIR: the paper's Figure 4, the trial's learned max(G1, G2)
// against the true discounted CDF of rollouts of its policy.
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

namespace fdpi::suite::analyze {
namespace fs = std::filesystem;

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

  const rl::analysis::Rollouts ro = rollouts(run, states, tail, seed, det, gamma_c);
  const std::vector<double>& truth = ro.truth;
  const std::vector<double> learned =
      rl::analysis::learned_at(ro, [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U, Eigen::VectorXf& g) {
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

}  // namespace fdpi::suite::analyze
