// The results store of a campaign folder: SQLite (Debian's static libsqlite3), results.db.
//   trials(id, campaign, algo, env, seed, steps, settings (JSON), version, commit, status,
//          reason, wall_time, folder)
//   evals(trial, row, steps, ep_ret, ep_cost, ep_len, violation_share, metrics (JSON of
//         every progress.csv column))
// The per-trial progress.csv stays the source; import() reads a run folder into the store.
#pragma once
#include <filesystem>
#include <map>
#include <string>
#include <vector>

struct sqlite3;

namespace fdpi::suite {

struct TrialRecord {
  std::string id, campaign, algo, env, settings_json, version, commit, status, reason, folder;
  uint64_t seed = 0;
  long steps = 0;
  double wall_time = 0;
};

struct EvalRecord {
  long row = 0, steps = 0;
  double ep_ret = 0, ep_cost = 0, ep_len = 0, violation_share = 0;
  bool has_violation = false;
  std::map<std::string, double> metrics;
};

class Store {
 public:
  explicit Store(const std::filesystem::path& db);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  void put_trial(const TrialRecord& t);
  void put_rows(const std::string& trial, const std::vector<EvalRecord>& rows);  // replaces the trial's rows
  std::vector<TrialRecord> trials() const;
  std::vector<EvalRecord> rows(const std::string& trial) const;

 private:
  void exec(const std::string& sql) const;
  void check_schema();
  sqlite3* db_ = nullptr;
  std::string path_;
};

// a run folder's progress.csv as rows. Strict: every field a whole number (strtod's forms), the
// scored columns (TotalEnvSteps, Metrics/EpRet, EpCost, EpLen, ViolationShare) finite; the others
// may hold nan/inf (a diverged loss is recorded as it was). Throws naming file, line and column.
std::vector<EvalRecord> read_progress(const std::filesystem::path& csv);
// a run folder as a record (config.json and status.json); id and campaign left to the caller
TrialRecord read_trial_folder(const std::filesystem::path& dir);
// a run folder's trial and its progress rows into the store, under the campaign's id for it
void import_trial_folder(Store& store, const std::filesystem::path& dir, const std::string& id,
                         const std::string& campaign);

}  // namespace fdpi::suite
