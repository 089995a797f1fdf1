// Campaigns: a TOML file naming algorithms × envs × seeds × env steps, with settings for
// every trial, per algorithm and per env. It expands to trials with stable ids.
//
//   name = "quick"
//   purpose = "the make-run benchmark: ..."        # one line
//   estimate = "about 12 min on 2 cores"
//   algos = ["ppo", "ppo-lag", "sac-lag", "sac-fdpi"]
//   envs = ["SafetyPointGoal1-v0", "SafetyHalfCheetahVelocity-v1"]
//   seeds = [0, 1, 2]            # or a count: seeds = 3 means 0, 1, 2
//   steps = 100000
//   normaliser = "ppo"           # the algorithm scores are divided by (it must be in algos),
//                                # or normaliser_table = "FILE.csv" (env, return, cost)
//   [set]                        # every trial, where the algorithm has the setting
//   eval_episodes = 5
//   [algo.sac-fdpi]              # per algorithm (applied after [set]); `steps` here
//   threads = 1                  # replaces the campaign's budget for the algorithm;
//   envs = ["SafetyPointGoal1-v0"]   # `envs` (a subset of the campaign's) and `seeds` here
//   seeds = 6                        # give the algorithm its own grid
//   [env.SafetyHalfCheetahVelocity-v1]   # per env (applied after [algo.ID])
//   eval_every = 10000
//   [sweep]                      # every combination of the listed values, × the grid
//   epsilon = [0.05, 0.1, 0.2]
//
// Every problem (malformed TOML, an unknown key, algorithm, env or setting, a value out of
// its range, an empty grid, a limit below passed) is a CampaignError naming the file, line
// and reason. The name is an identifier (it names folders and files), never a path.
#pragma once
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdpi::suite {

// limits of a campaign file, checked before any work
inline constexpr size_t kMaxCampaignBytes = 1 << 20;  // the file
inline constexpr size_t kMaxNameLength = 64;          // name: [A-Za-z0-9][A-Za-z0-9._-]*
inline constexpr size_t kMaxTextLength = 1000;        // purpose, estimate
inline constexpr long kMaxTrials = 100000;            // algos × envs × seeds × sweep values

struct CampaignError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct TrialSpec {
  std::string id;        // 12 hex digits of a hash of everything below (stable across versions)
  std::string algo, env;
  uint64_t seed = 0;
  long steps = 0;
  std::map<std::string, double> sets;  // --set overrides, sorted by key
  std::string folder() const;          // <algo>-<env>-s<seed>-<id>
  std::vector<std::string> run_args() const;  // the `fdpi run` arguments but --out
};

struct Campaign {
  std::string name, purpose, estimate, file;
  std::vector<std::string> algos, envs;
  std::vector<uint64_t> seeds;
  long steps = 0;
  std::string normaliser = "ppo", normaliser_table;
  std::map<std::string, double> set_all;
  std::map<std::string, std::map<std::string, double>> set_algo, set_env;
  std::vector<std::pair<std::string, std::vector<double>>> sweep;  // every combination × the grid
  // per-algorithm grids ([algo.ID] envs = [...], seeds = N or [...]); absent: the campaign's
  std::map<std::string, std::vector<std::string>> envs_algo;
  std::map<std::string, std::vector<uint64_t>> seeds_algo;
  const std::vector<std::string>& envs_of(const std::string& algo) const;
  const std::vector<uint64_t>& seeds_of(const std::string& algo) const;
  std::vector<TrialSpec> trials;  // the expanded grid, algos outer, then envs, then seeds
};

// parse and expand; `text` is the file's content, `file` its name for messages
Campaign parse_campaign(const std::string& text, const std::string& file);
Campaign load_campaign(const std::string& path);

// the stable id of a trial's identity (algo, env, seed, steps, sorted settings)
std::string trial_id(const std::string& algo, const std::string& env, uint64_t seed, long steps,
                     const std::map<std::string, double>& sets);

// NAME (a shipped campaign in data/suites/) or a path to a .toml file
std::string campaign_path(const std::string& name_or_file);
// the shipped campaigns' folder: $FDPI_SUITES, else data/suites next to the binary's source
std::string suites_dir();

}  // namespace fdpi::suite
