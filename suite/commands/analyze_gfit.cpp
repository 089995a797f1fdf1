// fdpi analyze g-fit RUN_DIR: policy evaluation of G alone on a checkpoint's replay.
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

  const rl::analysis::Rollouts ro = rollouts(run, states, tail, seed, false, gamma_c);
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
    score("trial", run.at_step, -1, -1, rl::analysis::learned_at(ro, trial_g), replay_violating(trial_g), gamma_c);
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
    const std::vector<double> g_roll = rl::analysis::learned_at(ro, [&](const rl::nn::Mat<float>& X, const rl::nn::Mat<float>& U,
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
        score(red, u, loss / double(n), gap / double(n), rl::analysis::learned_at(ro, fit_g), replay_violating(fit_g), s["gamma_c"]);
        loss = gap = 0;
      }
    }
  }
  if (csv) std::fclose(csv);
  return 0;
}

}  // namespace fdpi::suite::analyze
