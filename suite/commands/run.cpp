// fdpi run: train one trial and write an OmniSafe-style run folder:
//   config.json    every setting, the seed, the binary's version
//   progress.csv   one row per evaluation (TotalEnvSteps, Metrics/EpRet, Metrics/EpCost, ...)
//   checkpoint.bin the final parameters (name, count, float32 values per vector)
//   status.json    running / interrupted / finished / failed, with pid, host, start time
//   state/         the durable checkpoints (rl/train/checkpoint.hpp) that --resume reads
// fdpi run --resume DIR continues a trial from its newest checkpoint; SIGINT / SIGTERM
// write a checkpoint, mark the trial interrupted and exit 128 + signal.
// fdpi status DIR...: what each run folder holds (a "running" trial whose process is gone
// shows as interrupted). fdpi algos: the algorithms with their settings.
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

std::string host_name() {
  char h[256] = {0};
  if (gethostname(h, sizeof h - 1) != 0) return "unknown";
  return h;
}


// status.json, written atomically: status, message, pid, host, start time, last update
struct Status {
  fs::path dir;
  std::string started = utc_now();
  void write(const std::string& status, const std::string& msg) const {
    nlohmann::json j = {{"status", status},       {"message", msg},      {"pid", long(getpid())},
                        {"host", host_name()},    {"started", started}, {"updated", utc_now()},
                        {"commit", commit()}};
    try {
      rl::write_file_atomic(dir / "status.json", j.dump(2) + "\n");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s\n", e.what());
    }
  }
};

// an exclusive lock on DIR/.lock for the trial's lifetime (released by the kernel when the
// process dies, kill -9 included): the test of "is this trial still running"
int lock_run_dir(const fs::path& dir) {
  const fs::path p = dir / ".lock";
  const int fd = ::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + p.string() + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void write_params(const fs::path& dir, const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params) {
  std::string b;
  for (auto& [name, v] : params) {
    const uint64_t n = v->size(), len = name.size();
    b.append(reinterpret_cast<const char*>(&len), sizeof len);
    b.append(name);
    b.append(reinterpret_cast<const char*>(&n), sizeof n);
    b.append(reinterpret_cast<const char*>(v->data()), n * sizeof(float));
  }
  rl::write_file_atomic(dir / "checkpoint.bin", b);
}

// One trial's durable run: the progress file, the checkpoint store and the safe-point hook
// that writes checkpoints (at evaluations, every checkpoint_every seconds, on a signal).
class Durable {
 public:
  Durable(const fs::path& dir, const Settings& s, rl::Trainer& t)
      : dir_(dir), s_(s), trainer_(t), store_(dir / "state") {}
  ~Durable() {
    if (csv_) std::fclose(csv_);
  }

  // load the newest checkpoint (if any) into the trainer and open progress.csv where it left off
  void open(bool resume) {
    uint64_t csv_bytes = 0;
    if (resume) {
      std::string note;
      auto payload = store_.load(note);
      if (!note.empty()) std::fprintf(stderr, "warning: %s\n", note.c_str());
      if (payload) {
        sim::StateIO r(*payload);
        store_.read_position(r);
        r.val("csv.bytes", csv_bytes);
        check_progress(csv_bytes);
        trainer_.persist(r);
        if (rl::RecordRing* ring = trainer_.replay()) {
          store_.restore_ring(*ring, trainer_.resimulator());
          if (!store_.restore_note().empty()) {
            // a rebuilt replay (or a new actions log) is part of the trial's history
            char secs[32];
            std::snprintf(secs, sizeof secs, "%.1f", store_.stats().seconds);
            const std::string line = store_.restore_note() + " (" + secs + " s)";
            std::printf("%s\n", line.c_str());
            std::fflush(stdout);
            std::ofstream(dir_ / "resumes.log", std::ios::app) << "  replay: " << line << "\n";
          }
        }
        if (!r.at_end()) throw sim::StateError("checkpoint has data the code does not read (another version?)");
        resumed_ = true;
      } else {
        std::printf("no checkpoint in %s yet: the trial starts again from step 0\n", (dir_ / "state").c_str());
      }
    }
    const fs::path p = dir_ / "progress.csv";
    if (fs::exists(p)) fs::resize_file(p, csv_bytes);  // rows after the checkpoint are written again
    csv_ = std::fopen(p.c_str(), "ab");
    if (!csv_) throw std::runtime_error("cannot open " + p.string() + ": " + std::strerror(errno));
    header_ = csv_bytes > 0;
    last_ = std::chrono::steady_clock::now();
  }
  bool resumed() const { return resumed_; }

  // the rows the checkpoint counted must all be in progress.csv (checked before anything changes)
  void check_progress(uint64_t csv_bytes) const {
    const fs::path p = dir_ / "progress.csv";
    const uint64_t have = fs::exists(p) ? fs::file_size(p) : 0;
    if (have < csv_bytes)
      throw sim::StateError(p.string() + " holds " + std::to_string(have) + " bytes, but the checkpoint was written "
                            "when it held " + std::to_string(csv_bytes) + ": rows the trial had written are missing "
                            "(a folder copied while its trial ran, progress.csv before state/checkpoint.bin?); put "
                            "back the whole progress.csv of that checkpoint");
  }
  std::FILE* csv() const { return csv_; }

  void checkpoint() {
    if (std::fflush(csv_) != 0 || ::fsync(fileno(csv_)) != 0)
      throw std::runtime_error("cannot write " + (dir_ / "progress.csv").string() + ": " + std::strerror(errno));
    uint64_t csv_bytes = uint64_t(std::ftell(csv_));
    store_.save(trainer_.replay(), [&](sim::StateIO& w) {
      w.val("csv.bytes", csv_bytes);
      trainer_.persist(w);
    });
    last_ = std::chrono::steady_clock::now();
  }

  // the trainers' safe-point hook
  rl::SafePoint hook() {
    return [this](bool evaluated) {
      const bool stop = g_signal != 0;
      const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count();
      const double every = s_["checkpoint_every"];
      if (stop || (evaluated && s_.flag("checkpoint_at_eval")) || (every > 0 && since >= every)) checkpoint();
      return stop;
    };
  }

  const rl::CheckpointStats& stats() const { return store_.stats(); }

  // one progress row: the fixed columns, then the metrics; the header (fixed names, then the
  // metric names) before the first row of the file
  void row(const std::string& fixed_header, const std::string& fixed, const std::vector<std::pair<std::string, double>>& metrics) {
    std::string h = fixed_header;
    for (const auto& [k, v] : metrics) h += "," + k;
    if (!header_) {
      write(h + "\n");
      header_ = true;
      columns_checked_ = true;
    } else if (!columns_checked_) {
      // a resumed trial: the rows this binary writes must have the columns of the file's header
      std::ifstream f(dir_ / "progress.csv");
      std::string have;
      std::getline(f, have);
      if (have != h)
        throw std::runtime_error((dir_ / "progress.csv").string() + " has the columns\n  " + have +
                                 "\nbut this binary writes\n  " + h +
                                 "\n(a binary of another version); resume the trial with the binary that started it");
      columns_checked_ = true;
    }
    std::string line = fixed;
    for (const auto& [k, v] : metrics) line.append(",").append(exact(v));
    write(line + "\n");
    std::fflush(csv_);
  }

 private:
  fs::path dir_;
  const Settings& s_;
  rl::Trainer& trainer_;
  rl::TrialStore store_;
  void write(const std::string& text) {
    if (std::fputs(text.c_str(), csv_) < 0)
      throw std::runtime_error("cannot write " + (dir_ / "progress.csv").string() + ": " + std::strerror(errno));
  }
  std::FILE* csv_ = nullptr;
  bool header_ = false, resumed_ = false, columns_checked_ = false;
  std::chrono::steady_clock::time_point last_;
};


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

// the evaluated trainers' progress rows (the FDPI off-policy family, FCSRL)
struct EvalWriter {
  Durable& d;
  bool tty;
  long total;
  bool nav;  // navigation envs add the freeze instruments (the evaluation's speed)
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  long last_bar = 0, steps = 0;
  void row(const rl::EvalRow& r) {
    steps = r.steps;
    char times[64];
    std::snprintf(times, sizeof times, "%.3f,%.1f", r.time_total, r.fps);
    const std::string line = std::to_string(r.steps) + "," + exact(r.ep_ret) + "," + exact(r.ep_cost) + "," +
                             exact(r.ep_len) + "," + exact(r.train_ret) + "," + exact(r.train_cost) + "," + times + "," +
                             std::to_string(r.updates) + "," + exact(r.feasible_ratio) + "," + exact(r.dual_active) +
                             "," + exact(r.violation_share) + (nav ? "," + exact(r.speed) + "," + exact(r.still_share) : "");
    d.row(std::string("TotalEnvSteps,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/EpRet,Train/EpCost,Time/Total,"
                      "Time/FPS,Train/Updates,FeasibleRatio,DualActive,ViolationShare") +
              (nav ? ",Metrics/Speed,Metrics/StillShare" : ""),
          line, r.metrics);
    if (tty) std::printf("\r\033[K");
    std::printf("step %9ld  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.ep_ret, r.ep_cost, r.ep_len,
                r.fps);
    std::fflush(stdout);
  }
  void tick(long s) {
    steps = s;
    if (!tty || s - last_bar < 1000) return;
    last_bar = s;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double frac = double(s) / double(total);
    const double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
    const int w = 30, filled = int(frac * w);
    std::printf("\r[%.*s%*s] %5.1f%%  %ld/%ld  ETA %4.0fs", filled, "##############################", w - filled, "",
                100 * frac, s, total, eta);
    std::fflush(stdout);
  }
};

void on_policy_row(Durable& d, const rl::EpochRow& r, bool nav) {
  char times[64];
  std::snprintf(times, sizeof times, "%.3f,%.1f", r.time_total, r.fps);
  const std::string line = std::to_string(r.steps) + "," + std::to_string(r.epoch) + "," + exact(r.ep_ret) + "," +
                           exact(r.ep_cost) + "," + exact(r.ep_len) + "," + std::to_string(r.episodes) + "," +
                           exact(r.value_r) + "," + exact(r.value_c) + "," + times +
                           (nav ? "," + exact(r.speed) + "," + exact(r.still_share) : "");
  // navigation envs add the freeze instruments: the rollout policy's speed
  d.row(std::string("TotalEnvSteps,Train/Epoch,Metrics/EpRet,Metrics/EpCost,Metrics/EpLen,Train/Episodes,"
                    "Value/reward,Value/cost,Time/Total,Time/FPS") +
            (nav ? ",Metrics/Speed,Metrics/StillShare" : ""),
        line, r.metrics);
  std::printf("step %9ld  epoch %4d  EpRet %9.3f  EpCost %7.2f  EpLen %6.1f  fps %7.0f\n", r.steps, r.epoch, r.ep_ret,
              r.ep_cost, r.ep_len, r.fps);
  std::fflush(stdout);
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
      Durable d(dir, s, trainer);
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
      Durable d(dir, s, trainer);
      d.open(resume);
      EvalWriter w{d, tty, long(s["steps"]), spec.family == "nav"};
      const bool done = trainer.run([&](const rl::EvalRow& r) { w.row(r); }, [&](long k) { w.tick(k); }, d.hook());
      return finish(d, done, w.steps, learner->parameters());
    }
    auto learner = rl::make_algorithm(algo, spec.obs_dim, spec.act_dim, s, sim::derive_seed(seed, 7));
    rl::OffPolicyTrainer trainer(env_id, *learner, s, seed);
    Durable d(dir, s, trainer);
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
  Status st{dir};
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

int cmd_algos(const std::vector<std::string>& argv) {
  const Args args(argv, {}, {}, "fdpi algos");
  for (const auto& a : rl::algorithms()) {
    std::printf("%s: %s\n", a.id.c_str(), a.summary.c_str());
    const Settings s = merged_settings(a.id);
    for (const auto& [k, v] : s.values())
      std::printf("    %-18s %-10g %-26s %s\n", k.c_str(), v, s.range(k).text().c_str(), s.docs().at(k).c_str());
  }
  return 0;
}

int cmd_status(const std::vector<std::string>& argv) {
  if (argv.empty()) throw UsageError("fdpi status: name one or more run folders");
  int rc = 0;
  for (const auto& out : argv) {
    const fs::path dir(out);
    if (!fs::exists(dir / "config.json")) {
      std::printf("%-40s missing (no config.json)\n", out.c_str());
      rc = 1;
      continue;
    }
    std::string status = "unknown", msg;
    nlohmann::json st;
    if (fs::exists(dir / "status.json")) {
      st = read_json(dir / "status.json");
      status = st.value("status", "unknown");
      msg = st.value("message", "");
    }
    if (status == "running" && !run_dir_locked(dir)) {
      status = "interrupted";
      msg = "its process (pid " + std::to_string(st.value("pid", 0L)) + " on " + st.value("host", std::string("?")) +
            ") is gone; fdpi run --resume continues it";
    }
    long rows = -1;
    {
      std::ifstream f(dir / "progress.csv");
      std::string line;
      while (std::getline(f, line)) ++rows;
    }
    std::printf("%-40s %-12s rows %ld%s%s\n", out.c_str(), status.c_str(), std::max(rows, 0L), msg.empty() ? "" : "  ",
                msg.c_str());
  }
  return rc;
}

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
  Status st{dir};
  const int rc = run_trial(algo, env_id, s, seed, dir, out, false, st);
  ::close(lock);
  return rc;
}

}  // namespace fdpi::suite
