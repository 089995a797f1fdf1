// Reading a run folder back: its config.json (algorithm, env, seed, every setting) and the
// final parameters in checkpoint.bin, for the analysis commands and the suite.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/algo/settings.hpp"
#include "rl/nn/mlp.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/env.hpp"

namespace fdpi::suite {

nlohmann::json read_json(const std::filesystem::path& p);

// A field of a JSON object read from `file`, checked: `where` is its path for the message
// (say "scores[3]"), and a missing field or one of another type is a UsageError naming the
// file, the field and the type accepted, never the JSON library's own words.
std::string json_string(const nlohmann::json& obj, const std::string& key, const std::string& file,
                        const std::string& where = "");
double json_number(const nlohmann::json& obj, const std::string& key, const std::string& file,
                   const std::string& where = "");  // finite
uint64_t json_uint(const nlohmann::json& obj, const std::string& key, const std::string& file,
                   const std::string& where = "");

// a progress-row number: the shortest text that strtod reads back as exactly v (a value that is
// a float widened, as most metrics are, prints as the float's shortest form); nan, inf, -inf
std::string exact(double v);

// now, UTC, as 2026-12-15T08:11:31Z (status.json, resumes.log, references)
std::string utc_now();

// a duration for people: "42 s", "3.5 min", "1.2 h"
std::string hms(double seconds);

struct RunInfo {
  std::string algo, env, commit;
  uint64_t seed = 0;
  rl::Settings settings;
};
// UsageError when the folder holds no readable trial
RunInfo read_run(const std::filesystem::path& dir);

// true while a live process holds the trial's lock (DIR/.lock): a "running" status.json
// whose lock is free belongs to a process that is gone
bool run_dir_locked(const std::filesystem::path& dir);

// what a trial's folder says: "missing", "finished", "failed", "running" (locked by a live
// process) or "interrupted"; the commit that ran it and the status message
std::string trial_state(const std::filesystem::path& dir, std::string& commit, std::string& reason);

// loads checkpoint.bin's vectors into params by name; every vector must be present with
// its size, or a runtime_error names the first that is not
void load_params(const std::filesystem::path& dir,
                 const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params);

// the FPI-family learner of a run folder with its parameters loaded: the final ones
// (checkpoint.bin of a finished trial), or with `snapshot` those of the trial's newest
// state checkpoint (state/checkpoint.bin of a running or interrupted trial); `replay` also
// restores the replay of that checkpoint (the trainer is kept for it). For the analysis
// commands and bench_update's UpdateOnTrial; `cmd` names the caller in its errors.
struct LoadedRun {
  RunInfo info;
  const sim::EnvSpec* spec = nullptr;
  std::unique_ptr<rl::OffPolicyAlgorithm<float>> algo;
  std::unique_ptr<rl::OffPolicyTrainer> trainer;  // with `replay` only
  long at_step = -1;  // the snapshot's sample count (-1: the final parameters)
};
void load_learner(LoadedRun& r, const std::filesystem::path& dir, const std::string& cmd, bool snapshot,
                  bool replay = false);

}  // namespace fdpi::suite
