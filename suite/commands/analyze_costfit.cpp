// fdpi analyze cost-fit RUN_DIR | --random ENV: can a critic of G's shape learn the one-step cost?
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
#include "rl/analysis/cost_fit.hpp"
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
  rl::analysis::Rollouts ro;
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
    ro = rollouts(spec->id, nullptr, states, tail, seed, false, st["gamma_c"]);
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
    ro = rollouts(run, states, tail, seed, false, st["gamma_c"]);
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
  const int B = int(st["batch"]);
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
  const std::vector<int> hidden(size_t(st.integer("layers")), st.integer("hidden"));
  rl::nn::AdamConfig opt;
  opt.lr = st["lr"];
  opt.clip_norm = st["grad_clip"];
  const long nro = long(ro.truth.size());
  for (const std::string& in : inputs) {
    // the same start and the same batches for every input set
    rl::analysis::CostFitCritic net(in, *spec, hidden, opt, sim::derive_seed(seed, 77));
    buf.reseed(sim::derive_seed(seed, 78));
    rl::Batch<float> b;
    auto report = [&](long u, double loss) {
      const double vr = net.mean_where(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0; });
      const double vh = held.size() ? net.mean_where(held.x, held.u, held.size(), [&](long i) { return held.c(i) > 0; })
                                    : std::nan("");
      const double vo = net.mean_where(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] >= 1.0; });
      const double fo = net.mean_where(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] < 1.0; });
      std::printf("%-8s %6d %9ld %10.6f %10.4f %10.4f %10.4f %10.4f\n", in.c_str(), net.dims(), u, loss, vr, vh, vo, fo);
      if (csv) std::fprintf(csv, "%s,%ld,%.9g,%.9g,%.9g,%.9g,%.9g\n", in.c_str(), u, loss, vr, vh, vo, fo);
      std::fflush(stdout);
    };
    double loss = 0;
    long n = 0;
    for (long u = 1; u <= updates; ++u) {
      buf.sample_old(B, size_t(holdout), b);
      loss += net.update(b);
      ++n;
      if (u % every == 0 || u == updates) {
        report(u, loss / double(n));
        loss = 0;
        n = 0;
      }
    }
    // by depth: the states grouped by their largest hazard bin (rl/analysis/cost_fit.hpp)
    rl::analysis::CostFitCritic::Bands bands(rl::analysis::depth_edges(spec->hazard_reading));
    const std::vector<double>& edges = bands.edges;
    const double top = edges.back() - 1e-4;
    const size_t nbands = edges.size() - 1;
    net.tally(probe.x, probe.u, probe.size(), [&](long i) { return probe.c(i) > 0 ? 0 : -1; }, bands);
    net.tally(held.x, held.u, held.size(), [&](long i) { return held.c(i) > 0 ? 1 : -1; }, bands);
    net.tally(ro.X, ro.U, nro, [&](long i) { return ro.truth[size_t(i)] >= 1.0 ? 2 : 3; }, bands);
    std::printf("%-8s by the largest hazard bin: count / mean prediction of the replay's violating samples, "
                "the held-out ones', the rollouts' violating and cost-free states\n", in.c_str());
    for (size_t band = 0; band < nbands; ++band) {
      std::printf("  [%.4f, %.4f%c", edges[band], std::min(top, edges[band + 1]), band + 1 == nbands ? ']' : ')');
      for (int q = 0; q < 4; ++q)
        std::printf("  %7ld %7.3f", bands.count[q][band],
                    bands.count[q][band] ? bands.sum[q][band] / double(bands.count[q][band]) : NAN);
      std::printf("\n");
    }
    std::printf("\n");
  }
  if (csv) std::fclose(csv);
  return 0;
}

}  // namespace fdpi::suite::analyze
