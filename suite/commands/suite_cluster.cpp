// fdpi suite merge DIR|FILE.db... [--out FILE]
//   every results store the folders hold (results.db and the shard stores results.shard-I-of-N.db)
//   merged into one (default: the first folder's results.db); suite/cluster/merge.hpp
// fdpi suite status DIR [--shards N]
//   every trial of the folder's campaign: finished / running / interrupted / failed / missing,
//   and the shard that owns it (N: the shard stores' count, else --shards), so that exactly
//   what is missing can be resubmitted
// fdpi suite slurm NAME|FILE --out DIR [--shards N] [--partition P] [--time T] [--cpus C]
//                  [--max-parallel K] [--signal-lead S] [--account A]
//   writes DIR/slurm/<campaign>.sbatch, a job array of N shards (one `fdpi suite run --shard`
//   per task), and prints the sbatch line
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "rl/train/checkpoint.hpp"
#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/cluster/merge.hpp"
#include "suite/cluster/shard.hpp"
#include "suite/commands/commands.hpp"
#include "suite/paths.hpp"
#include "suite/run_folder.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> positional(const std::vector<std::string>& argv, std::vector<std::string>& rest) {
  std::vector<std::string> pos;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i].rfind("--", 0) == 0) {
      rest.assign(argv.begin() + long(i), argv.end());
      return pos;
    }
    pos.push_back(argv[i]);
  }
  return pos;
}

// "D-HH:MM:SS", "HH:MM:SS", "MM:SS" or minutes, as Slurm takes --time; seconds, or -1
long slurm_seconds(const std::string& t) {
  long days = 0;
  std::string rest = t;
  const auto dash = t.find('-');
  if (dash != std::string::npos) {
    try {
      days = std::stol(t.substr(0, dash));
    } catch (...) {
      return -1;
    }
    rest = t.substr(dash + 1);
  }
  std::vector<long> parts;
  std::stringstream ss(rest);
  for (std::string p; std::getline(ss, p, ':');) {
    if (p.empty() || p.find_first_not_of("0123456789") != std::string::npos || p.size() > 6) return -1;
    parts.push_back(std::stol(p));
  }
  long s = 0;
  if (dash != std::string::npos) {  // D-HH[:MM[:SS]]
    if (parts.empty() || parts.size() > 3) return -1;
    s = parts[0] * 3600 + (parts.size() > 1 ? parts[1] * 60 : 0) + (parts.size() > 2 ? parts[2] : 0);
  } else if (parts.size() == 1) {
    s = parts[0] * 60;  // minutes
  } else if (parts.size() == 2) {
    s = parts[0] * 60 + parts[1];
  } else if (parts.size() == 3) {
    s = parts[0] * 3600 + parts[1] * 60 + parts[2];
  } else {
    return -1;
  }
  return days * 86400 + s;
}

}  // namespace

int suite_merge(const std::vector<std::string>& argv) {
  std::vector<std::string> rest;
  const auto pos = positional(argv, rest);
  const Args args(rest, {"out"}, {}, "fdpi suite merge");
  if (pos.empty()) throw UsageError("fdpi suite merge: name campaign folders (or store files) to merge");
  std::vector<fs::path> sources;
  for (const auto& p : pos) {
    if (fs::is_directory(p)) {
      const auto shards = shard_stores(p);
      const fs::path whole = fs::path(p) / "results.db";
      if (fs::exists(whole)) sources.push_back(whole);
      for (const auto& s : shards) sources.push_back(s);
      if (shards.empty() && !fs::exists(whole)) throw UsageError("fdpi suite merge: " + p + " holds no results store");
    } else if (fs::exists(p)) {
      sources.push_back(p);
    } else {
      throw UsageError("fdpi suite merge: no folder or store " + p);
    }
  }
  const fs::path target = args.has("out") ? fs::path(args.str("out", "")) : fs::path(pos[0]) / "results.db";
  if (fs::is_directory(target)) throw UsageError("fdpi suite merge: --out names a store file, not the folder " + target.string());
  MergeResult r;
  try {
    r = merge_stores(sources, target);
  } catch (const MergeConflict& e) {
    std::fprintf(stderr, "error: %s\n(nothing was written; %s is as it was)\n", e.what(), target.c_str());
    return 1;
  }
  // the campaign file travels with the merged store (fdpi report, suite status)
  const fs::path campaign = target.parent_path() / "campaign.toml";
  if (!fs::exists(campaign))
    for (const auto& p : pos)
      if (fs::exists(fs::path(p) / "campaign.toml")) {
        fs::copy_file(fs::path(p) / "campaign.toml", campaign);
        break;
      }
  std::printf("merged %d stores into %s: %d trials (%d present twice with the same results, %d unfinished copies "
              "superseded)\n",
              r.stores, target.c_str(), r.trials, r.duplicates, r.superseded);
  return 0;
}

int suite_status(const std::vector<std::string>& argv) {
  std::vector<std::string> rest;
  const auto pos = positional(argv, rest);
  const Args args(rest, {"shards"}, {"all"}, "fdpi suite status");
  if (pos.size() != 1) throw UsageError("fdpi suite status: name one campaign folder");
  const fs::path dir(pos[0]);
  if (!fs::exists(dir / "campaign.toml"))
    throw UsageError("fdpi suite status: " + dir.string() + " holds no campaign.toml (not a campaign folder)");
  const Campaign c = load_campaign((dir / "campaign.toml").string());
  std::vector<Shard> found;
  shard_stores(dir.string(), &found);
  int n = 0;
  for (const Shard& s : found) {
    if (n && s.count != n)
      throw UsageError("fdpi suite status: " + dir.string() + " holds stores of shards of " + std::to_string(n) + " and of " +
                       std::to_string(s.count) + "; name the partition with --shards N");
    n = s.count;
  }
  if (args.has("shards")) n = int(args.integer("shards", 1, 1, 100000));
  const std::vector<int> owner = n ? assign_shards(c.trials, n) : std::vector<int>(c.trials.size(), 0);
  std::map<std::string, int> total;
  std::map<int, std::map<std::string, int>> per_shard;
  std::vector<int> redo;  // shards with work left
  std::printf("campaign %s in %s: %zu trials%s\n", c.name.c_str(), dir.c_str(), c.trials.size(),
              n ? (", " + std::to_string(n) + " shards").c_str() : " (not sharded)");
  std::printf("%-9s %-12s %-12s %-30s %5s  %s\n", "shard", "state", "algo", "env", "seed", "folder / reason");
  for (size_t i = 0; i < c.trials.size(); ++i) {
    const TrialSpec& t = c.trials[i];
    std::string commit_of, reason;
    const std::string st = trial_state(dir / t.folder(), commit_of, reason);
    ++total[st];
    ++per_shard[owner[i]][st];
    if (st != "finished" && st != "running" && std::find(redo.begin(), redo.end(), owner[i]) == redo.end())
      redo.push_back(owner[i]);
    if (st != "finished" || args.has("all"))
      std::printf("%-9s %-12s %-12s %-30s %5llu  %s%s%s\n", n ? (std::to_string(owner[i]) + "/" + std::to_string(n)).c_str() : "-",
                  st.c_str(), t.algo.c_str(), t.env.c_str(), (unsigned long long)t.seed, t.folder().c_str(),
                  reason.empty() || st == "finished" ? "" : ": ", st == "finished" ? "" : reason.c_str());
  }
  const char* states[] = {"finished", "running", "interrupted", "failed", "missing"};
  std::printf("\n");
  if (n) {
    std::printf("%-9s", "shard");
    for (const char* s : states) std::printf(" %11s", s);
    std::printf("  store\n");
    for (int k = 0; k < n; ++k) {
      std::printf("%-9s", (std::to_string(k) + "/" + std::to_string(n)).c_str());
      for (const char* s : states) std::printf(" %11d", per_shard[k][s]);
      const std::string store = store_file(Shard{k, n});
      std::printf("  %s\n", fs::exists(dir / store) ? store.c_str() : "(none yet)");
    }
  }
  std::printf("%-9s", "all");
  for (const char* s : states) std::printf(" %11d", total[s]);
  std::printf("\n");
  std::sort(redo.begin(), redo.end());
  if (!redo.empty()) {
    std::string list;
    for (int k : redo) list.append(list.empty() ? "" : ",").append(std::to_string(k));
    if (n) {
      const fs::path script = dir / "slurm" / (c.name + ".sbatch");
      std::printf("shards with work left: %s\n  resubmit: sbatch --array=%s %s\n", list.c_str(), list.c_str(),
                  fs::exists(script) ? script.c_str() : "<the campaign's sbatch script>");
    } else {
      std::printf("work left: fdpi suite run %s --out %s continues it\n", (dir / "campaign.toml").c_str(), dir.c_str());
    }
  } else if (total["running"] == 0) {
    std::printf("every trial finished%s\n", n ? "; fdpi suite merge gathers the shard stores" : "");
  }
  return 0;
}

int suite_slurm(const std::vector<std::string>& argv) {
  std::vector<std::string> rest;
  const auto pos = positional(argv, rest);
  const Args args(rest, {"out", "shards", "partition", "time", "cpus", "max-parallel", "signal-lead", "account"}, {},
                  "fdpi suite slurm");
  if (pos.size() != 1) throw UsageError("fdpi suite slurm: name one campaign (NAME or FILE.toml)");
  const Campaign c = load_campaign(campaign_path(pos[0]));
  const fs::path out = fs::absolute(args.required("out")).lexically_normal();
  const std::string time = args.str("time", "24:00:00");
  const long limit = slurm_seconds(time);
  if (limit <= 0)
    throw UsageError("fdpi suite slurm: --time must be a Slurm time (minutes, MM:SS, HH:MM:SS or D-HH:MM:SS), got '" + time + "'");
  for (const char* k : {"partition", "account"})  // they go into the script's #SBATCH lines
    if (args.has(k) && !is_identifier(args.str(k, ""), 200, ","))
      throw UsageError(std::string("fdpi suite slurm: --") + k +
                       " takes a Slurm name (letters, digits, '-', '_', '.', ',' for a list; at most 200), got '" +
                       args.str(k, "").substr(0, 80) + "'");
  const int cpus = int(args.integer("cpus", 2, 1, 1024));
  const long lead = args.integer("signal-lead", std::min<long>(300, limit / 4), 1, 65535);
  if (lead >= limit) throw UsageError("fdpi suite slurm: --signal-lead must be below the time limit");
  int max_threads = 1;
  double core_s = 0;
  for (const auto& t : c.trials) max_threads = std::max(max_threads, trial_threads(t)), core_s += trial_core_seconds(t);
  if (max_threads > cpus)
    throw UsageError("fdpi suite slurm: a trial of the campaign uses " + std::to_string(max_threads) +
                     " threads, more than --cpus " + std::to_string(cpus));
  const int jobs = cpus / max_threads;
  // by default, enough shards that each finishes within about one time limit
  const long by_time = long(std::ceil(core_s / (double(cpus) * double(limit - lead) * 0.8)));
  const int shards = int(args.integer("shards", std::clamp<long>(by_time, 1, long(c.trials.size())), 1,
                                      std::max<long>(1, long(c.trials.size()))));
  const int parallel = int(args.integer("max-parallel", shards, 1, 100000));
  const fs::path script = inside(out / "slurm", c.name + ".sbatch", "fdpi suite slurm: the batch script");
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string fdpi_word = shell_word(self, "fdpi suite slurm: the fdpi binary's path"),
                    out_word = shell_word(out.string(), "fdpi suite slurm: --out");
  std::error_code ec;
  fs::create_directories(out / "slurm", ec);
  if (ec) throw UsageError("fdpi suite slurm: cannot create " + (out / "slurm").string() + ": " + ec.message());
  // the campaign file the tasks run: a copy beside the results, so later edits do not reach a running array
  {
    std::ifstream src(c.file);
    std::stringstream text;
    text << src.rdbuf();
    rl::write_file_atomic(out / "campaign.toml", text.str());
  }
  std::string throttle;  // %K: at most K tasks at once
  if (parallel < shards) throttle.append("%").append(std::to_string(parallel));
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# written by fdpi suite slurm (fdpi " << version() << ", commit " << commit() << ") for the campaign " << c.name
    << ":\n# " << c.trials.size() << " trials in " << shards << " shards balanced by estimated cost (about "
    << std::lround(core_s / 3600.0 * 10) / 10.0 << " core-hours in all); `fdpi suite status " << out.string()
    << "` shows them.\n"
    << "#SBATCH --job-name=fdpi-" << c.name << "\n"
    << "#SBATCH --array=0-" << shards - 1 << throttle << "\n"
    << "#SBATCH --cpus-per-task=" << cpus << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --time=" << time << "\n";
  if (args.has("partition")) s << "#SBATCH --partition=" << args.str("partition", "") << "\n";
  if (args.has("account")) s << "#SBATCH --account=" << args.str("account", "") << "\n";
  s << "#SBATCH --requeue\n"
    << "#SBATCH --open-mode=append\n"
    << "#SBATCH --output=" << (out / "slurm").string() << "/shard-%a.log\n"
    << "# " << lead << " s before the time limit the batch shell gets SIGUSR1: the shard's trials checkpoint\n"
    << "# (SIGTERM), then the task requeues itself and its next start resumes them\n"
    << "#SBATCH --signal=B:USR1@" << lead << "\n"
    << "set -u\n"
    << "FDPI=" << fdpi_word << "\n"
    << "OUT=" << out_word << "\n"
    << "echo \"$(date -u +%FT%TZ) shard ${SLURM_ARRAY_TASK_ID}/" << shards
    << " of job ${SLURM_ARRAY_JOB_ID} on $(hostname), start ${SLURM_RESTART_COUNT:-0}\"\n"
    << "\"$FDPI\" suite run \"$OUT/campaign.toml\" --out \"$OUT\" --shard \"${SLURM_ARRAY_TASK_ID}/" << shards
    << "\" --jobs " << jobs << " &\n"
    << "pid=$!\n"
    << "requeue=0\n"
    << "# the time limit is near: checkpoint, then requeue\n"
    << "trap 'echo \"$(date -u +%FT%TZ) SIGUSR1: the time limit is near; the trials checkpoint, then the task requeues\"; "
       "requeue=1; kill -TERM $pid 2>/dev/null' USR1\n"
    << "# scancel, preemption, scontrol requeue: checkpoint (Slurm requeues or ends the task)\n"
    << "trap 'echo \"$(date -u +%FT%TZ) SIGTERM: the trials checkpoint\"; kill -TERM $pid 2>/dev/null' TERM\n"
    << "while :; do wait $pid; rc=$?; kill -0 $pid 2>/dev/null || break; done\n"
    << "echo \"$(date -u +%FT%TZ) shard ${SLURM_ARRAY_TASK_ID}: fdpi suite run exited $rc\"\n"
    << "if [ $requeue = 1 ]; then\n"
    << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"\n"
    << "fi\n"
    << "exit $rc\n";
  rl::write_file_atomic(script, s.str());
  fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  std::printf("wrote %s: %zu trials in %d shards, %d CPUs and %s per task, %d trial(s) at a time per task\n"
              "submit with:\n  sbatch %s\nthen: fdpi suite status %s; when every trial finished: fdpi suite merge %s && "
              "fdpi report %s\n",
              script.c_str(), c.trials.size(), shards, cpus, time.c_str(), jobs, script.c_str(), out.c_str(), out.c_str(),
              out.c_str());
  return 0;
}

}  // namespace fdpi::suite
