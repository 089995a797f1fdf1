// fdpi suite list | show NAME | import DIR... --store FILE: the shipped campaigns, one
// campaign's trials with their estimated cost, and run folders into a store.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "rl/train/trial_settings.hpp"
#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "suite/cluster/shard.hpp"
#include "suite/commands/commands.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

int suite_list() {
  const std::string dir = suites_dir();
  if (!fs::exists(dir)) throw UsageError("fdpi suite list: no campaign folder " + dir);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const Campaign c = load_campaign(f.string());
    std::printf("%-14s %5zu trials  %-28s %s\n", f.stem().c_str(), c.trials.size(), c.estimate.c_str(),
                c.purpose.c_str());
  }
  return 0;
}

int suite_show(const std::string& name) {
  const Campaign c = load_campaign(campaign_path(name));
  std::printf("campaign %s (%s): %s\n", c.name.c_str(), c.file.c_str(), c.purpose.c_str());
  std::printf("%zu algorithms x %zu envs x %zu seeds x %ld env steps", c.algos.size(), c.envs.size(), c.seeds.size(),
              c.steps);
  std::string own;  // the algorithms with their own grid
  for (const auto& a : c.algos)
    if (c.envs_algo.count(a) || c.seeds_algo.count(a))
      own += (own.empty() ? "" : "; ") + a + ": " + std::to_string(c.envs_of(a).size()) + " envs x " +
             std::to_string(c.seeds_of(a).size()) + " seeds";
  if (!own.empty()) std::printf(" (own grids: %s)", own.c_str());
  std::printf(" = %zu trials; normaliser %s\n", c.trials.size(),
              c.normaliser.empty() ? c.normaliser_table.c_str() : c.normaliser.c_str());
  double core_s = 0;
  std::printf("%-14s %-12s %-32s %5s %10s  %s\n", "id", "algo", "env", "seed", "core time", "settings");
  for (const TrialSpec& t : c.trials) {
    const double s = trial_core_seconds(t);
    core_s += s;
    std::string sets;
    for (const auto& [k, v] : t.sets) sets += (sets.empty() ? "" : " ") + k + "=" + exact(v);  // as read back
    std::printf("%-14s %-12s %-32s %5llu %10s  %s\n", t.id.c_str(), t.algo.c_str(), t.env.c_str(),
                (unsigned long long)t.seed, hms(s).c_str(), sets.c_str());
  }
  std::printf("estimate: %.2f core-hours (one trial per core at the throughputs per algorithm built into the binary, "
              "measured on one machine: a loaded or slower one takes longer%s%s)\n", core_s / 3600,
              c.estimate.empty() ? "" : "; the campaign says ", c.estimate.c_str());
  return 0;
}

int suite_import(const std::vector<std::string>& argv) {
  std::vector<std::string> dirs;
  std::string store_path;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--store") {
      if (i + 1 >= argv.size()) throw UsageError("fdpi suite import: --store needs a file");
      store_path = argv[++i];
    } else if (argv[i].rfind("--", 0) == 0) {
      throw UsageError("fdpi suite import: unknown option '" + argv[i] + "' (options: --store FILE)");
    } else {
      dirs.push_back(argv[i]);
    }
  }
  if (dirs.empty() || store_path.empty()) throw UsageError("fdpi suite import: usage: fdpi suite import DIR... --store FILE");
  Store store(store_path);
  int n = 0;
  for (const auto& d : dirs) {
    const RunInfo r = read_run(d);
    // the id of an imported folder: its identity as the campaign grid would compute it
    std::map<std::string, double> sets;
    const rl::Settings def = rl::trial_settings(r.algo);
    for (const auto& [k, v] : r.settings.values())
      if (def.has(k) && def[k] != v && k != "steps") sets[k] = v;
    const std::string id = trial_id(r.algo, r.env, r.seed, long(r.settings["steps"]), sets);
    import_trial_folder(store, d, id, "imported");
    ++n;
  }
  std::printf("imported %d run folders into %s\n", n, store_path.c_str());
  return 0;
}

}  // namespace fdpi::suite
