// fdpi suite list | show NAME|FILE | run NAME|FILE [--out DIR] [--jobs N] [--shard I/N] [--rerun]
//            [--retry-failed] [--time-limit S [--min-seeds K]] | import DIR... [--store FILE]
//            (merge, status, slurm: suite_cluster.cpp)
// A campaign's trials run as `fdpi run` child processes, side by side, each in its own run
// folder under the campaign folder; results.db (SQLite) gathers every trial and row.
#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "rl/train/checkpoint.hpp"
#include "rl/train/trial_settings.hpp"
#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "suite/campaign/suite_lock.hpp"
#include "suite/cluster/shard.hpp"
#include "suite/commands/commands.hpp"
#include "suite/paths.hpp"
#include "suite/run_folder.hpp"
#include "suite/version.hpp"

extern char** environ;

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

volatile std::sig_atomic_t g_stop = 0, g_signals = 0;
extern "C" void on_suite_signal(int sig) {
  g_stop = sig;
  g_signals = g_signals + 1;
}




struct Running {
  pid_t pid;
  size_t index;
  std::chrono::steady_clock::time_point start;
};


int run(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi suite run: name a campaign (NAME or FILE.toml)");
  const Campaign c = load_campaign(campaign_path(argv[0]));
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()),
                  {"out", "jobs", "shard", "time-limit", "min-seeds"}, {"rerun", "retry-failed"}, "fdpi suite run");
  // --time-limit S: no trial starts once S seconds have passed (those running then finish), and
  // the trials run in step (below), so that what finished in time is balanced; the first K seeds
  // of every algorithm (--min-seeds K) run whatever the time
  const bool limited = args.has("time-limit");
  if (args.has("min-seeds") && !limited) throw UsageError("fdpi suite run: --min-seeds goes with --time-limit");
  const double time_limit = double(args.integer("time-limit", 0, 0, 10000000));
  const size_t min_seeds = size_t(args.integer("min-seeds", 0, 0, 100000));
  const fs::path out = args.has("out") ? fs::path(args.str("out", "")) : inside("runs", "suite-" + c.name, "the campaign folder");
  // every trial's folder is a name inside `out` (suite/paths.hpp), checked before anything is written
  auto trial_dir = [&](const TrialSpec& t) { return inside(out, t.folder(), "fdpi suite run: the trial folder"); };
  for (const TrialSpec& t : c.trials) trial_dir(t);
  // a shard of the campaign: --shard I/N, else the Slurm array task's
  std::optional<Shard> shard;
  if (args.has("shard")) shard = parse_shard(args.str("shard", ""));
  else if ((shard = shard_from_slurm()))
    std::printf("shard %d/%d from the Slurm array task %s\n", shard->index, shard->count, std::getenv("SLURM_ARRAY_TASK_ID"));
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw UsageError("fdpi suite run: cannot create " + out.string() + ": " + ec.message());
  // one campaign (or one shard of it) per folder at a time
  const std::string lock_name = shard ? ".suite.shard-" + shard->label() + ".lock" : ".suite.lock";
  const SuiteLock lock(out / lock_name, shard ? " (shard " + std::to_string(shard->index) + "/" +
                                                               std::to_string(shard->count) + ")"
                                                         : "");
  {  // the campaign file beside its trials (atomically: the shards of a job array write it at once)
    std::ifstream src(c.file);
    std::stringstream text;
    text << src.rdbuf();
    const fs::path dst = out / "campaign.toml";
    std::ifstream old(dst);
    std::stringstream had;
    if (old) had << old.rdbuf();
    if (!old || had.str() != text.str()) rl::write_file_atomic(dst, text.str());
  }
  const unsigned cores = [] {
    const char* slurm = std::getenv("SLURM_CPUS_PER_TASK");  // the allocation, not the node
    const int n = slurm ? std::atoi(slurm) : 0;
    return n > 0 ? unsigned(n) : std::max(1u, std::thread::hardware_concurrency());
  }();
  int max_threads = 1;
  for (const auto& t : c.trials) max_threads = std::max(max_threads, trial_threads(t));
  const int jobs = int(args.integer("jobs", std::max(1, int(cores) / max_threads), 1, 256));
  const bool rerun = args.has("rerun"), retry = args.has("retry-failed");
  Store store(out / store_file(shard));
  const std::vector<int> owner = shard ? assign_shards(c.trials, shard->count) : std::vector<int>(c.trials.size(), 0);
  const int mine = shard ? int(std::count(owner.begin(), owner.end(), shard->index)) : int(c.trials.size());
  if (shard)
    std::printf("shard %d/%d: %d of the campaign's %zu trials (store %s)\n", shard->index, shard->count, mine,
                c.trials.size(), store_file(shard).c_str());

  // decide each trial's fate
  std::vector<size_t> pending;
  std::vector<std::string> failed_list;
  std::vector<bool> resume(c.trials.size(), false);
  int skipped = 0, other_version = 0, failed_before = 0;
  for (size_t i = 0; i < c.trials.size(); ++i) {
    if (shard && owner[i] != shard->index) continue;
    const TrialSpec& t = c.trials[i];
    const fs::path dir = trial_dir(t);
    std::string commit_of, reason;
    const std::string st = trial_state(dir, commit_of, reason);
    if (st == "finished") {
      if (commit_of != commit()) ++other_version;
      if (rerun && commit_of != commit()) {
        fs::remove_all(dir);
        pending.push_back(i);
      } else {
        ++skipped;
        import_trial_folder(store, dir, t.id, c.name);
      }
    } else if (st == "failed") {
      if (retry) {
        fs::remove_all(dir);
        pending.push_back(i);
      } else {
        ++failed_before;
        failed_list.push_back(t.folder() + ": " + reason + " (failed earlier)");
        import_trial_folder(store, dir, t.id, c.name);
        std::printf("failed earlier (not rerun; --retry-failed reruns): %s: %s\n", t.folder().c_str(), reason.c_str());
      }
    } else if (st == "running") {
      std::printf("waiting for %s to stop (a trial of a suite that ended; it checkpoints on SIGTERM)\n",
                  t.folder().c_str());
      std::fflush(stdout);
      if (!wait_until_stopped(dir, 120))
        throw UsageError("fdpi suite run: " + dir.string() + " is being run by another process (still after 120 s)");
      resume[i] = trial_state(dir, commit_of, reason) == "interrupted";
      if (!resume[i] && trial_state(dir, commit_of, reason) == "finished") {
        ++skipped;
        import_trial_folder(store, dir, t.id, c.name);
        continue;
      }
      pending.push_back(i);
    } else {
      resume[i] = st == "interrupted";
      pending.push_back(i);
    }
  }
  // a trial's round: the rank of its seed among its algorithm's seeds; with a time limit the
  // trials run in step, each algorithm through the same share of its seeds (an algorithm with
  // 30 seeds runs three of them per seed of one with 10), the costliest first at a tie
  auto round_of = [&](size_t i) {
    const auto& seeds = c.seeds_of(c.trials[i].algo);
    return size_t(std::find(seeds.begin(), seeds.end(), c.trials[i].seed) - seeds.begin());
  };
  auto share_of = [&](size_t i) { return double(round_of(i)) / double(c.seeds_of(c.trials[i].algo).size()); };
  if (limited)
    std::stable_sort(pending.begin(), pending.end(), [&](size_t a, size_t b) {
      if (share_of(a) != share_of(b)) return share_of(a) < share_of(b);
      return trial_core_seconds(c.trials[a]) > trial_core_seconds(c.trials[b]);
    });
  std::printf("campaign %s: %d trials; %d finished already%s, %zu to run (%d resumed from their checkpoints), %d jobs\n",
              c.name.c_str(), mine, skipped,
              other_version ? (" (" + std::to_string(other_version) + " by another version)").c_str() : "", pending.size(),
              int(std::count(resume.begin(), resume.end(), true)), jobs);
  if (limited)
    std::printf("time limit: no trial starts after %s (the algorithms in step through their seeds; the first %zu "
                "seeds of each whatever the time)\n",
                hms(time_limit).c_str(), min_seeds);
  std::fflush(stdout);

  const bool tty = isatty(fileno(stdout));
  {  // no SA_RESTART: a signal must interrupt waitpid so that it can be forwarded
    struct sigaction sa = {};
    sa.sa_handler = on_suite_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
  }
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<Running> running;
  size_t next = 0, done = 0;
  int failures = 0;
  double est_total = 0, est_done = 0;
  for (size_t i : pending) est_total += trial_core_seconds(c.trials[i]);
  const auto t0 = std::chrono::steady_clock::now();
  // the trials' environment: ours, and FDPI_SUITE_PID, by which a trial knows to stop with its
  // suite (run.cpp sets its parent-death signal)
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "FDPI_SUITE_PID=", 15) != 0) env_strings.push_back(*e);
  env_strings.push_back("FDPI_SUITE_PID=" + std::to_string(long(getpid())));
  std::vector<char*> child_env;
  for (auto& e : env_strings) child_env.push_back(e.data());
  child_env.push_back(nullptr);
  auto spawn = [&](size_t i) {
    const TrialSpec& t = c.trials[i];
    const fs::path dir = trial_dir(t);
    std::vector<std::string> a = {self};
    if (resume[i]) {
      a.insert(a.end(), {"run", "--resume", dir.string()});
    } else {
      const auto ra = t.run_args();
      a.insert(a.end(), ra.begin(), ra.end());
      a.insert(a.end(), {"--out", dir.string()});
    }
    std::vector<char*> cargs;
    for (auto& s : a) cargs.push_back(s.data());
    cargs.push_back(nullptr);
    fs::create_directories(dir);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    const std::string log = (dir / "log.txt").string();
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    // its own process group: a terminal's Ctrl-C reaches the suite only, which passes one
    // SIGTERM on (two signals would end a trial before its checkpoint)
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, self.c_str(), &fa, &attr, cargs.data(), child_env.data());
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start a trial: " + std::string(std::strerror(rc)));
    running.push_back({pid, i, std::chrono::steady_clock::now()});
    if (!tty) {
      std::printf("start  %s%s\n", t.folder().c_str(), resume[i] ? " (resume)" : "");
      std::fflush(stdout);
    }
  };
  auto bar = [&]() {
    if (!tty) return;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double frac = est_total > 0 ? est_done / est_total : 0;
    const double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
    const int w = 30, filled = int(frac * w);
    std::string names;
    for (const Running& r : running) names += " " + c.trials[r.index].algo + "/" + c.trials[r.index].env.substr(6, 12);
    std::printf("\r\033[K[%.*s%*s] %zu/%zu  ETA %s  running:%s", filled, "##############################", w - filled, "",
                done, pending.size(), eta > 0 ? hms(eta).c_str() : "-", names.c_str());
    std::fflush(stdout);
  };
  int forwarded = 0;  // one SIGTERM to the trials per signal received
  size_t not_started = 0;
  auto may_start = [&](size_t i) {
    if (!limited || round_of(i) < min_seeds) return true;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < time_limit;
  };
  while ((next < pending.size() || !running.empty())) {
    while (!g_stop && next < pending.size() && int(running.size()) < jobs) {
      if (may_start(pending[next])) {
        spawn(pending[next++]);
        continue;
      }
      // past the limit: skip to the next trial of the first rounds, if any is left
      size_t j = next;
      while (j < pending.size() && !may_start(pending[j])) ++j;
      if (j == pending.size()) {
        not_started += pending.size() - next;
        pending.resize(next);
        break;
      }
      std::rotate(pending.begin() + long(next), pending.begin() + long(j), pending.begin() + long(j) + 1);
    }
    if (next >= pending.size() && running.empty()) break;
    bar();
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) {
        if (g_stop && forwarded < int(g_signals)) {
          forwarded = int(g_signals);
          for (const Running& r : running) ::kill(r.pid, SIGTERM);  // they checkpoint and exit 143
        }
        continue;
      }
      break;
    }
    const auto it = std::find_if(running.begin(), running.end(), [&](const Running& r) { return r.pid == pid; });
    if (it == running.end()) continue;
    const TrialSpec& t = c.trials[it->index];
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const fs::path dir = trial_dir(t);
    try {
      import_trial_folder(store, dir, t.id, c.name);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s: %s\n", dir.c_str(), e.what());
    }
    ++done;
    est_done += trial_core_seconds(t);
    if (tty) std::printf("\r\033[K");
    if (code == 0) {
      std::printf("done   %s (%s)\n", t.folder().c_str(), hms(secs).c_str());
    } else if (code == 130 || code == 143) {
      std::printf("interrupted %s (checkpoint written; the next suite run resumes it)\n", t.folder().c_str());
    } else {
      ++failures;
      std::string commit_of, reason;
      const std::string now = trial_state(dir, commit_of, reason);
      // "interrupted" with a reason: stopped by its folder (a damaged checkpoint, a full disk),
      // not by its learning; the next run resumes it once the cause is seen to
      const char* what = now == "failed" ? "FAILED" : "NEEDS ATTENTION";
      failed_list.push_back(t.folder() + ": " + what + ": " + reason);
      std::printf("%s %s (exit %d): %s (log: %s)\n", what, t.folder().c_str(), code, reason.c_str(),
                  (dir / "log.txt").c_str());
    }
    std::fflush(stdout);
    running.erase(it);
  }
  if (g_stop) {
    std::printf("campaign interrupted; `fdpi suite run %s --out %s` continues it\n", argv[0].c_str(), out.c_str());
    return 128 + int(g_stop);
  }
  std::printf("campaign %s: %zu run, %d failed (%d failed earlier); results in %s\n", c.name.c_str(), done, failures,
              failed_before, (out / store_file(shard)).c_str());
  if (not_started)
    std::printf("time limit reached: %zu trial(s) not started; `fdpi suite run %s --out %s` runs them\n", not_started,
                argv[0].c_str(), out.c_str());
  if (failures + failed_before > 0) {
    // not a success: the store lacks these trials' scores (exit 1; --retry-failed reruns them)
    std::printf("%d trial(s) failed or need attention:\n", failures + failed_before);
    for (const std::string& f : failed_list) std::printf("  %s\n", f.c_str());
    return 1;
  }
  return not_started ? 3 : 0;  // 3: a part of the campaign, by the time limit
}


}  // namespace

int cmd_suite(const std::vector<std::string>& argv) {
  const std::string usage =
      "fdpi suite list | show NAME | run NAME [--out DIR] [--jobs N] [--shard I/N] [--time-limit S [--min-seeds K]] | "
      "import DIR... --store FILE | "
      "merge DIR... [--out FILE] | status DIR [--shards N] | slurm NAME --out DIR [--shards N] [--partition P] "
      "[--time T] [--cpus C] [--max-parallel K]";
  if (argv.empty()) throw UsageError("fdpi suite: " + usage);
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  try {
    if (argv[0] == "list") return suite_list();
    if (argv[0] == "show") {
      if (rest.size() != 1) throw UsageError("fdpi suite show: name one campaign");
      return suite_show(rest[0]);
    }
    if (argv[0] == "run") return run(rest);
    if (argv[0] == "import") return suite_import(rest);
    if (argv[0] == "merge") return suite_merge(rest);
    if (argv[0] == "status") return suite_status(rest);
    if (argv[0] == "slurm") return suite_slurm(rest);
  } catch (const CampaignError& e) {
    throw UsageError(e.what());
  }
  throw UsageError("fdpi suite: unknown subcommand '" + argv[0] + "' (" + usage + ")");
}

}  // namespace fdpi::suite
