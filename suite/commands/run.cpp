// fdpi run: train one trial and write an OmniSafe-style run folder:
//   config.json    every setting, the seed, the binary's version
//   progress.csv   one row per evaluation (TotalEnvSteps, Metrics/EpRet, Metrics/EpCost, ...)
//   checkpoint.bin the final parameters (name, count, float32 values per vector)
//   status.json    running / interrupted / finished / failed, with pid, host, start time
//   state/         the durable checkpoints (rl/train/checkpoint.hpp) that --resume reads
// fdpi run --resume DIR continues a trial from its newest checkpoint; SIGINT / SIGTERM
// write a checkpoint, mark the trial interrupted and exit 128 + signal.
// fdpi status and fdpi algos: suite/commands/status.cpp; the run folder's writer: suite/trial_writer.hpp.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rl/algo/registry.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"
#include "rl/train/on_policy.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"
#include "suite/run_folder.hpp"
#include "suite/trial_writer.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
using rl::Settings;
namespace fs = std::filesystem;
namespace {

volatile std::sig_atomic_t g_signal = 0;
timespec g_first_signal = {};
// the first SIGINT/SIGTERM asks for a checkpoint and a stop; a second one a second or more
// later ends the process at once. One within the second is the same request arriving twice
// (a batch system signalling every process of a job, and the suite passing its own on).
extern "C" void on_stop_signal(int sig) {
  timespec now = {};
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  if (g_signal == 0) {
    g_signal = sig;
    g_first_signal = now;
    return;
  }
  const double since = double(now.tv_sec - g_first_signal.tv_sec) + 1e-9 * double(now.tv_nsec - g_first_signal.tv_nsec);
  if (since < 1.0) return;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}


// a NaN/inf stopped the trial: everything written is kept, status failed, exit 3
int trial_failed(const Status& st, const std::string& out, const rl::NonFinite& e) {
  st.write("failed", e.what());
  std::fprintf(stderr, "error: trial stopped: %s; run folder %s kept, marked failed\n", e.what(), out.c_str());
  return 3;
}

int interrupted(const Status& st, const std::string& out, long steps) {
  const int sig = int(g_signal);
  st.write("interrupted", std::string("stopped by ") + (sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal") +
                              " at step " + std::to_string(steps) + "; fdpi run --resume continues it");
  std::fprintf(stderr, "interrupted: checkpoint written at step %ld; continue with: fdpi run --resume %s\n", steps,
               out.c_str());
  return 128 + sig;
}

Settings merged_settings(const std::string& algo) { return rl::trial_settings(algo); }

// the trial itself, once the run folder, its settings and its lock are in place
int run_trial(const std::string& algo, const std::string& env_id, const Settings& s, uint64_t seed, const fs::path& dir,
              const std::string& out, bool resume, Status& st) {
  Eigen::setNbThreads(1);
  const sim::EnvSpec& spec = sim::find_env(env_id)->spec;
  const bool tty = isatty(fileno(stdout));
  g_signal = 0;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  // a trial of `fdpi suite run` stops with its suite, kill -9 included: SIGTERM when the parent
  // dies (a checkpoint, then exit 143; the next suite run resumes it)
  if (const char* suite_pid = std::getenv("FDPI_SUITE_PID")) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != pid_t(std::atol(suite_pid))) std::raise(SIGTERM);  // it is gone already
  }
  st.write("running", "");
  std::printf("%s %s on %s, seed %llu, %ld steps -> %s\n", resume ? "resume" : "run", algo.c_str(), env_id.c_str(),
              (unsigned long long)seed, long(s["steps"]), out.c_str());
  std::fflush(stdout);

  auto finish = [&](Durable& d, bool done, long steps, auto params) {
    if (!done) return interrupted(st, out, steps);
    write_params(dir, params);
    st.write("finished", "");
    if (tty) std::printf("\r\033[K");
    std::printf("finished: run folder %s\n", out.c_str());
    (void)d;
    return 0;
  };
  try {
    if (rl::is_on_policy(algo)) {
      auto learner = rl::make_on_policy_algorithm(algo, spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
      rl::OnPolicyTrainer trainer(env_id, *learner, s, seed);
      Durable d(dir, s, trainer, g_signal);
      d.open(resume);
      long steps = 0;
      const bool done = trainer.run(
          [&](const rl::EpochRow& r) {
            steps = r.steps;
            on_policy_row(d, r, spec.family == "nav");
          },
          d.hook());
      return finish(d, done, steps, learner->parameters());
    }
    if (rl::is_fcsrl(algo)) {
      auto learner = rl::make_fcsrl(spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
      rl::FcsrlTrainer trainer(env_id, *learner, s, seed);
      Durable d(dir, s, trainer, g_signal);
      d.open(resume);
      EvalWriter w{d, tty, long(s["steps"]), spec.family == "nav"};
      const bool done = trainer.run([&](const rl::EvalRow& r) { w.row(r); }, [&](long k) { w.tick(k); }, d.hook());
      return finish(d, done, w.steps, learner->parameters());
    }
    auto learner = rl::make_algorithm(algo, spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
    rl::OffPolicyTrainer trainer(env_id, *learner, s, seed);
    Durable d(dir, s, trainer, g_signal);
    d.open(resume);
    EvalWriter w{d, tty, long(s["steps"]), spec.family == "nav"};
    const bool done = trainer.run([&](const rl::EvalRow& r) { w.row(r); }, [&](long k) { w.tick(k); }, d.hook());
    return finish(d, done, w.steps, learner->parameters());
  } catch (const rl::NonFinite& e) {
    return trial_failed(st, out, e);
  } catch (const sim::BadAction& e) {
    // the learner's own action broke (a diverged policy): a failed trial, not bad input
    return trial_failed(st, out, rl::NonFinite(std::string("the policy's action is not finite: ") + e.what()));
  } catch (const std::exception& e) {
    // an unwritable or full folder, a damaged or foreign checkpoint: nothing about the trial
    // itself failed, and it does not claim to be finished; it stays resumable once the cause
    // is seen to ("failed" is kept for a trial that broke: a NaN, a diverged action)
    try {
      st.write("interrupted", std::string("needs attention: ") + e.what());
    } catch (const std::exception&) {
    }
    throw;
  }
}

void write_config(const fs::path& dir, const std::string& algo, const std::string& env_id, uint64_t seed,
                  const Settings& s) {
  nlohmann::ordered_json j;
  j["algo"] = algo;
  j["env"] = env_id;
  j["seed"] = seed;
  j["version"] = FDPI_VERSION;
  j["commit"] = commit();
  j["platform"] = numeric_platform();
  nlohmann::ordered_json set = nlohmann::ordered_json::object();
  for (const auto& [k, v] : s.values()) set[k] = v;  // doubles round-trip exactly
  j["settings"] = set;
  rl::write_file_atomic(dir / "config.json", j.dump(2) + "\n");
}

void validate(const std::string& algo, const std::string& env_id, const Settings& s) {
  // a request that cannot fit in memory is refused before anything is built
  {
    const sim::EnvSpec& spec = sim::find_env(env_id)->spec;
    std::string detail;
    const double need = rl::trial_memory_bytes(algo, spec.obs_dim, spec.act_dim, s, detail);
    const double have = rl::available_memory_bytes();
    if (have > 0 && need > have) {
      char b[160];
      std::snprintf(b, sizeof b, "about %.2f GiB, and the machine has %.2f GiB available", need / 1073741824.0,
                    have / 1073741824.0);
      throw UsageError("fdpi run: this trial needs " + std::string(b) + " (" + detail +
                       "); lower buffer, hidden, layers, batch or num_envs");
    }
  }
  if (rl::is_on_policy(algo)) {
    if (s["steps"] < 1 || s["steps_per_epoch"] < 1 || s["batch"] < 1 || s["update_iters"] < 1 || s["eval_every"] < 1 ||
        s["steps_per_epoch"] > s["steps"])
      throw UsageError("fdpi run: steps, steps_per_epoch, batch, update_iters and eval_every must be >= 1, and "
                       "steps_per_epoch <= steps");
  } else if (rl::is_fcsrl(algo)) {
    try {
      rl::Fcsrl<float>::validate(s);
    } catch (const rl::UnknownSetting& e) {
      throw UsageError(std::string("fdpi run: ") + e.what());
    }
    if (s["steps"] < 1 || s["eval_every"] < 1 || s["eval_episodes"] < 1 || s["num_envs"] < 1 || s["batch"] < 1 ||
        s["buffer"] < 1 || s["action_repeat"] < 1 || s["collect_per_step"] < 1 || s["warmup_episodes"] < 0)
      throw UsageError("fdpi run: steps, eval_every, eval_episodes, num_envs, batch, buffer, action_repeat and "
                       "collect_per_step must be >= 1, warmup_episodes >= 0");
  } else if (s["steps"] < 1 || s["eval_every"] < 1 || s["num_envs"] < 1 || s["batch"] < 1 || s["buffer"] < s["batch"]) {
    throw UsageError("fdpi run: steps, eval_every, num_envs and batch must be >= 1 and buffer >= batch");
  }
}

// threads > 0 replaces the trial's threads setting for this process only: the rows are
// bit-identical for any thread count, so a trial may move to a machine (or a core) with more
int cmd_resume(const std::string& out, int threads) {
  const fs::path dir(out);
  if (!fs::exists(dir / "config.json"))
    throw UsageError("fdpi run --resume: " + out + " holds no trial (no config.json)");
  const nlohmann::json cfg = read_json(dir / "config.json");
  std::string algo, env_id;
  uint64_t seed = 0;
  Settings s;
  const std::string file = (dir / "config.json").string();
  try {
    algo = json_string(cfg, "algo", file);
    env_id = json_string(cfg, "env", file);
    seed = json_uint(cfg, "seed", file);
    if (!cfg.contains("settings") || !cfg["settings"].is_object()) throw UsageError(file + ": settings must be an object");
    s = merged_settings(algo);
    for (const auto& [k, v] : cfg.at("settings").items()) s.set_value(k, json_number(cfg["settings"], k, file, "settings"), algo);
  } catch (const UsageError& e) {
    throw UsageError(std::string("fdpi run --resume: ") + e.what());
  } catch (const std::exception& e) {
    throw UsageError("fdpi run --resume: " + (dir / "config.json").string() + " cannot be read back: " + e.what());
  }
  const int recorded = s.has("threads") ? s.integer("threads") : 1;
  if (threads > 0) {
    if (!s.has("threads"))
      throw UsageError("fdpi run --resume --threads: " + algo + " has no threads setting (it always runs on one); "
                       "resume it without --threads");
    s.set_value("threads", double(threads), algo);
  }
  if (!sim::find_env(env_id)) sim::make_env(env_id);
  if (fs::exists(dir / "status.json")) {
    const nlohmann::json st = read_json(dir / "status.json");
    const std::string status = st.value("status", "");
    if (status == "finished") {
      std::printf("%s: the trial is already finished; nothing to do\n", out.c_str());
      return 0;
    }
  }
  const int lock = lock_run_dir(dir);
  if (lock < 0) {
    std::string who;
    if (fs::exists(dir / "status.json")) {
      const nlohmann::json st = read_json(dir / "status.json");
      who = " (pid " + std::to_string(st.value("pid", 0L)) + " on " + st.value("host", std::string("?")) + ")";
    }
    throw UsageError("fdpi run --resume: " + out + " is still running" + who);
  }
  Status st(dir);
  if (fs::exists(dir / "status.json")) st.started = read_json(dir / "status.json").value("started", st.started);
  // every resume is recorded; one by another binary is said aloud (its numbers continue the
  // trial but are not bit-identical to what the first binary would have computed)
  const std::string first = cfg.value("commit", std::string("unknown"));
  if (first != commit())
    std::fprintf(stderr, "warning: %s was started by commit %s and is resumed by commit %s: the rows from here on "
                 "are not bit-identical to an uninterrupted run of the first binary\n", out.c_str(), first.c_str(), commit());
  // the same commit built for another CPU (or libxsmm's kernels for another one) rounds
  // differently: a trial moved to another machine kind says so as loudly as a new commit
  const std::string first_platform = cfg.value("platform", std::string("unknown (recorded since 5fd319a)"));
  const bool platform_differs = first_platform != numeric_platform();
  if (platform_differs)
    std::fprintf(stderr, "warning: %s was started on the numeric platform '%s' and is resumed on '%s': the rows from "
                 "here on are not bit-identical to an uninterrupted run on the first\n", out.c_str(),
                 first_platform.c_str(), numeric_platform().c_str());
  {
    std::ofstream f(dir / "resumes.log", std::ios::app);
    f << utc_now() << " host " << host_name() << " pid " << getpid() << " commit " << commit()
      << (first != commit() ? " (differs from the first, " + first + ")" : std::string())
      << (threads > 0 && threads != recorded
              ? " threads " + std::to_string(threads) + " (config.json: " + std::to_string(recorded) + ")"
              : std::string())
      << (platform_differs ? " platform '" + numeric_platform() + "' (differs from the first, '" + first_platform + "')"
                           : std::string())
      << "\n";
  }
  const int rc = run_trial(algo, env_id, s, seed, dir, out, true, st);
  ::close(lock);
  return rc;
}

}  // namespace

int cmd_run(const std::vector<std::string>& argv) {
  // --set may repeat: collect those first
  std::vector<std::string> rest, sets;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--set") {
      if (i + 1 >= argv.size()) throw UsageError("fdpi run: --set needs key=value");
      sets.push_back(argv[++i]);
    } else if (argv[i].rfind("--set=", 0) == 0) {
      sets.push_back(argv[i].substr(6));
    } else {
      rest.push_back(argv[i]);
    }
  }
  const Args args(rest, {"algo", "env", "steps", "seed", "out", "resume", "threads"}, {}, "fdpi run");
  if (args.has("resume")) {
    if (args.has("algo") || args.has("env") || args.has("steps") || args.has("seed") || args.has("out") || !sets.empty())
      throw UsageError("fdpi run --resume DIR takes no other option but --threads N (the trial's config.json has "
                       "the rest)");
    return cmd_resume(args.str("resume", ""), args.has("threads") ? int(args.integer("threads", 1, 1, 256)) : 0);
  }
  if (args.has("threads"))
    throw UsageError("fdpi run: --threads goes with --resume only; a new trial takes --set threads=N");
  const std::string algo = args.required("algo"), env_id = args.required("env");
  Settings s;
  try {
    s = merged_settings(algo);
  } catch (const rl::UnknownSetting& e) {
    throw UsageError(std::string("fdpi run: ") + e.what());
  }
  const sim::RegistryEntry* entry = sim::find_env(env_id);
  if (!entry) sim::make_env(env_id);  // UnknownEnv with the close matches
  // spec §1: the FDPI trainer scales velocity-task rewards (the OmniSafe runs do not)
  if (s.has("reward_scale") && env_id.find("Velocity") != std::string::npos && env_id.find("Swimmer") == std::string::npos)
    s.set("reward_scale=0.01", algo);
  for (const auto& a : sets) {
    try {
      s.set(a, algo);
    } catch (const rl::UnknownSetting& e) {
      throw UsageError(std::string("fdpi run: ") + e.what());
    }
  }
  if (args.has("steps")) s.set("steps=" + std::to_string(args.integer("steps", 0, 1, 1000000000)), algo);
  const uint64_t seed = args.seed("seed", 0);
  validate(algo, env_id, s);
  // the default folder never overwrites an earlier run: runs/<algo>-<env>-s<seed>[-N]
  std::string out = args.str("out", "");
  if (out.empty()) {
    const std::string base = "runs/" + algo + "-" + env_id + "-s" + std::to_string(seed);
    out = base;
    for (int n = 2; fs::exists(fs::path(out) / "config.json") || fs::exists(fs::path(out) / "progress.csv"); ++n)
      out = base + "-" + std::to_string(n);
  }
  const fs::path dir(out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UsageError("fdpi run: cannot create the run folder " + out + ": " + ec.message());
  if (fs::exists(dir / "progress.csv") || fs::exists(dir / "config.json"))
    throw UsageError("fdpi run: " + out + " already holds a run; choose another --out (or fdpi run --resume " + out + ")");
  if (::access(dir.c_str(), W_OK) != 0) throw UsageError("fdpi run: the run folder " + out + " is not writable");
  const int lock = lock_run_dir(dir);
  if (lock < 0) throw UsageError("fdpi run: " + out + " is in use by another trial");
  write_config(dir, algo, env_id, seed, s);
  Status st(dir);
  const int rc = run_trial(algo, env_id, s, seed, dir, out, false, st);
  ::close(lock);
  return rc;
}

}  // namespace fdpi::suite
