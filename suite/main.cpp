// fdpi: the benchmark suite's one binary.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "sim/core/env.hpp"
#include "sim/core/registry.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"
#include "suite/version.hpp"

namespace {

const char* kHelp = R"(fdpi )" FDPI_VERSION R"( - safe-RL benchmark suite (FDPI paper reproduction on Box2D/ODE simulators)

usage: fdpi <command> [options]

commands:
  envs [--json]                     list every env: id, obs dim, act dim, episode length, costs
  play --env ID [--policy P] [--episodes N] [--seed S] [--render FILE.svg|FILE.png]
                                    run a fixed policy and print per-episode return, cost,
                                    length and steps/s; P is random, zero, scripted (hazard
                                    avoider, the default) or seeker (ignores costs);
                                    --render draws episode 0 top-down
  run --algo ID --env ID [--steps N] [--seed S] [--out DIR] [--set key=value ...]
                                    train one trial; writes DIR/config.json, progress.csv
                                    (one row per evaluation), checkpoint.bin (final
                                    parameters), status.json, state/ (checkpoints)
  run --resume DIR                  continue an interrupted trial from its newest checkpoint
  status DIR...                     each run folder's state (running, interrupted, finished,
                                    failed) and its progress rows
  suite list | show NAME | run NAME [--out DIR] [--jobs N] [--shard I/N] [--rerun] [--retry-failed]
          [--time-limit S [--min-seeds K]]
  suite import DIR... --store FILE  campaigns of data/suites/ (or a .toml file): the trials,
                                    a core-hour estimate, running them side by side
                                    (--shard: one part of N, balanced by estimated cost)
  suite slurm NAME --out DIR [--shards N] [--partition P] [--time T] [--cpus C] [--max-parallel K]
                                    an sbatch script running the campaign as a job array
  suite merge DIR... [--out FILE]   the shard stores (results.shard-*.db) into one results.db
  suite status DIR [--shards N] [--all]
                                    every trial's state and owning shard; what to resubmit
  report DIR [--normaliser ALGO] [--safety-gym] [--bootstrap N]
                                    a campaign folder's tables, normalised scores, figures
  regress DIR --reference FILE [--update [--statistic last-10%|curve-mean]
          [--sides-return worse|both] [--sides-cost worse|both]] [--tolerance-return T] [--tolerance-cost T]
                                    a campaign's cost/return against a reference (exit 1
                                    when a regression or a change is shown; --update rewrites it)
  regress DIR --reference FILE --record-replicate
                                    the reference's seeds run again on another numeric platform,
                                    kept in FILE for the paired test's power
  regress DIR --golden FILE [--update]
                                    every progress row against the golden rows of this
                                    numeric platform, bit for bit (exit 1 when one moved)
  analyze random-walk [--p LIST] [--L LIST] [--samples N] [--gamma LIST] [--K LIST] [--csv FILE]
                                    the paper's Appendix A.3 walk beside its closed forms
  analyze feasibility DIR [--states N] [--deterministic] [--tail T] [--out DIR] [--snapshot [--replay]]
                                    learned max(G1,G2) against the true CDF of rollouts
  analyze violation DIR... [--svg FILE]
                                    replay violation share over the last 10 % of training
  analyze trajectories DIR [--seed S] [--out FILE.svg] [--snapshot]
                                    SAC-FDPI's primal and dual policies from one start
  analyze g-fit DIR [--g-target LIST] [--init fresh|trial] [--set K=V,...] [--updates N] [--every K] [--states N] [--csv FILE]
                                    fresh G twins fitted on a checkpoint's replay, policy fixed
  observe --env ID --states FILE|-  the observation, step cost and goal distance of hand-set
                                    Goal-task states (JSON lines: agent pose, goal, hazards,
                                    vases), for the differential tests against Safety-Gymnasium
  algos                             the algorithms, their settings, defaults and ranges
  scripted-table [--episodes N] [--seed S] [--csv FILE] [--threads T] [--env ID]
                                    both scripted policies on every navigation task
                                    (the reference table of data/reference/nav_scripted.csv)
  help, --help                      this text

Exit codes: 0 success, 1 runtime failure, 2 bad input (unknown env, malformed option),
3 trial stopped by a NaN/inf (marked failed), 130 / 143 interrupted by SIGINT / SIGTERM
(a checkpoint was written; fdpi run --resume continues).
)";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    std::fputs(kHelp, stdout);
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "envs") return fdpi::suite::cmd_envs(args);
    if (cmd == "play") return fdpi::suite::cmd_play(args);
    if (cmd == "scripted-table") return fdpi::suite::cmd_scripted_table(args);
    if (cmd == "run") return fdpi::suite::cmd_run(args);
    if (cmd == "algos") return fdpi::suite::cmd_algos(args);
    if (cmd == "status") return fdpi::suite::cmd_status(args);
    if (cmd == "analyze") return fdpi::suite::cmd_analyze(args);
    if (cmd == "suite") return fdpi::suite::cmd_suite(args);
    if (cmd == "report") return fdpi::suite::cmd_report(args);
    if (cmd == "regress") return fdpi::suite::cmd_regress(args);
    if (cmd == "observe") return fdpi::suite::cmd_observe(args);
    if (cmd == "--version" || cmd == "version") {
      std::printf("fdpi %s (commit %s)\n", fdpi::suite::version(), fdpi::suite::commit());
      return 0;
    }
    std::fprintf(stderr, "fdpi: unknown command '%s' (commands: envs, play, run, status, suite, report, regress, analyze, observe, algos, scripted-table, help)\n", cmd.c_str());
    return 2;
  } catch (const fdpi::suite::UsageError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const fdpi::sim::UnknownEnv& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const fdpi::sim::BadAction& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
