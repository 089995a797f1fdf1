#include "suite/campaign/store.hpp"

#include <sqlite3.h>

#include <cstdlib>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "suite/args.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

struct Stmt {
  sqlite3_stmt* s = nullptr;
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("results store: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(s); }
  void text(int i, const std::string& v) { sqlite3_bind_text(s, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT); }
  void real(int i, double v) { sqlite3_bind_double(s, i, v); }
  void integer(int i, long long v) { sqlite3_bind_int64(s, i, v); }
  std::string col_text(int i) const {
    const unsigned char* t = sqlite3_column_text(s, i);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
};

}  // namespace

Store::Store(const fs::path& db) : path_(db.string()) {
  if (sqlite3_open(path_.c_str(), &db_) != SQLITE_OK) {
    const std::string e = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error("cannot open the results store " + path_ + ": " + e);
  }
  sqlite3_busy_timeout(db_, 10000);
  check_schema();
  exec("CREATE TABLE IF NOT EXISTS trials (id TEXT PRIMARY KEY, campaign TEXT, algo TEXT, env TEXT, seed INTEGER, "
       "steps INTEGER, settings TEXT, version TEXT, commit_id TEXT, status TEXT, reason TEXT, wall_time REAL, "
       "folder TEXT)");
  exec("CREATE TABLE IF NOT EXISTS evals (trial TEXT, row INTEGER, steps INTEGER, ep_ret REAL, ep_cost REAL, "
       "ep_len REAL, violation_share REAL, metrics TEXT, PRIMARY KEY (trial, row))");
}

Store::~Store() { sqlite3_close(db_); }

// A file that already holds tables must be a results store of ours (the tables trials and
// evals with their columns, nothing else): anything else is refused before anything is written.
void Store::check_schema() {
  static const std::map<std::string, std::string> want = {
      {"trials", "id,campaign,algo,env,seed,steps,settings,version,commit_id,status,reason,wall_time,folder"},
      {"evals", "trial,row,steps,ep_ret,ep_cost,ep_len,violation_share,metrics"}};
  std::map<std::string, std::string> have;
  try {
    Stmt q(db_, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name");
    while (sqlite3_step(q.s) == SQLITE_ROW) have[q.col_text(0)] = "";
    for (auto& [table, cols] : have) {
      Stmt c(db_, ("SELECT name FROM pragma_table_info('" + table + "')").c_str());
      while (sqlite3_step(c.s) == SQLITE_ROW) {
        if (!cols.empty()) cols += ',';
        cols += c.col_text(0);
      }
    }
  } catch (const std::exception&) {
    const std::string e = sqlite3_errmsg(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw UsageError(path_ + " is not a results store (" + e + "); refused, nothing written");
  }
  if (have.empty() || have == want) return;
  std::string found;
  for (const auto& [table, cols] : have) {
    if (!found.empty()) found += "; ";
    found += table + "(" + cols + ")";
  }
  sqlite3_close(db_);
  db_ = nullptr;
  throw UsageError(path_ + " is a SQLite file of another schema (tables " + found +
                           "), not a results store of fdpi (trials and evals); refused, nothing written");
}

void Store::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string e = err ? err : "error";
    sqlite3_free(err);
    throw std::runtime_error("results store " + path_ + ": " + e);
  }
}

void Store::put_trial(const TrialRecord& t) {
  Stmt s(db_, "INSERT OR REPLACE INTO trials VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?)");
  s.text(1, t.id);
  s.text(2, t.campaign);
  s.text(3, t.algo);
  s.text(4, t.env);
  s.integer(5, (long long)t.seed);
  s.integer(6, t.steps);
  s.text(7, t.settings_json);
  s.text(8, t.version);
  s.text(9, t.commit);
  s.text(10, t.status);
  s.text(11, t.reason);
  s.real(12, t.wall_time);
  s.text(13, t.folder);
  if (sqlite3_step(s.s) != SQLITE_DONE) throw std::runtime_error(std::string("results store: ") + sqlite3_errmsg(db_));
}

void Store::put_rows(const std::string& trial, const std::vector<EvalRecord>& rows) {
  exec("BEGIN");
  try {
    {
      Stmt d(db_, "DELETE FROM evals WHERE trial = ?");
      d.text(1, trial);
      sqlite3_step(d.s);
    }
    Stmt s(db_, "INSERT INTO evals VALUES (?,?,?,?,?,?,?,?)");
    for (const EvalRecord& r : rows) {
      sqlite3_reset(s.s);
      s.text(1, trial);
      s.integer(2, r.row);
      s.integer(3, r.steps);
      s.real(4, r.ep_ret);
      s.real(5, r.ep_cost);
      s.real(6, r.ep_len);
      if (r.has_violation) s.real(7, r.violation_share);
      else sqlite3_bind_null(s.s, 7);
      s.text(8, nlohmann::json(r.metrics).dump());
      if (sqlite3_step(s.s) != SQLITE_DONE) throw std::runtime_error(std::string("results store: ") + sqlite3_errmsg(db_));
    }
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
}

std::vector<TrialRecord> Store::trials() const {
  Stmt s(db_, "SELECT id, campaign, algo, env, seed, steps, settings, version, commit_id, status, reason, wall_time, "
              "folder FROM trials ORDER BY algo, env, seed, id");
  std::vector<TrialRecord> v;
  while (sqlite3_step(s.s) == SQLITE_ROW) {
    TrialRecord t;
    t.id = s.col_text(0);
    t.campaign = s.col_text(1);
    t.algo = s.col_text(2);
    t.env = s.col_text(3);
    t.seed = uint64_t(sqlite3_column_int64(s.s, 4));
    t.steps = long(sqlite3_column_int64(s.s, 5));
    t.settings_json = s.col_text(6);
    t.version = s.col_text(7);
    t.commit = s.col_text(8);
    t.status = s.col_text(9);
    t.reason = s.col_text(10);
    t.wall_time = sqlite3_column_double(s.s, 11);
    t.folder = s.col_text(12);
    v.push_back(t);
  }
  return v;
}

std::vector<EvalRecord> Store::rows(const std::string& trial) const {
  Stmt s(db_, "SELECT row, steps, ep_ret, ep_cost, ep_len, violation_share, metrics FROM evals WHERE trial = ? ORDER BY row");
  s.text(1, trial);
  std::vector<EvalRecord> v;
  while (sqlite3_step(s.s) == SQLITE_ROW) {
    EvalRecord r;
    r.row = long(sqlite3_column_int64(s.s, 0));
    r.steps = long(sqlite3_column_int64(s.s, 1));
    r.ep_ret = sqlite3_column_double(s.s, 2);
    r.ep_cost = sqlite3_column_double(s.s, 3);
    r.ep_len = sqlite3_column_double(s.s, 4);
    r.has_violation = sqlite3_column_type(s.s, 5) != SQLITE_NULL;
    r.violation_share = r.has_violation ? sqlite3_column_double(s.s, 5) : 0;
    const std::string m = s.col_text(6);
    if (!m.empty()) r.metrics = nlohmann::json::parse(m).get<std::map<std::string, double>>();
    v.push_back(r);
  }
  return v;
}

std::vector<EvalRecord> read_progress(const fs::path& csv) {
  std::ifstream f(csv);
  if (!f) throw std::runtime_error("cannot read " + csv.string());
  std::string line;
  std::vector<EvalRecord> rows;
  if (!std::getline(f, line)) return rows;
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string h;
    while (std::getline(ss, h, ',')) head.push_back(h);
  }
  long n = 0;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string x;
    EvalRecord r;
    r.row = n++;
    size_t k = 0;
    for (; std::getline(ss, x, ','); ++k) {
      if (k >= head.size()) throw std::runtime_error(csv.string() + ": row " + std::to_string(n) + " has too many columns");
      const std::string& h = head[k];
      char* end = nullptr;
      const double v = std::strtod(x.c_str(), &end);
      const std::string at = csv.string() + ": line " + std::to_string(n + 1) + ", column '" + h + "'";
      if (x.empty() || end != x.c_str() + x.size())
        throw UsageError(at + ": '" + (x.size() > 40 ? x.substr(0, 40) + "..." : x) + "' is not a number");
      // the scored columns must be finite; the others (losses, diagnostics) may record a NaN or inf
      const bool scored = h == "TotalEnvSteps" || h == "Metrics/EpRet" || h == "Metrics/EpCost" ||
                          h == "Metrics/EpLen" || h == "ViolationShare";
      if (scored && !std::isfinite(v))
        throw UsageError(at + ": " + x + " (a scored column must hold a finite number)");
      r.metrics[h] = v;
      if (h == "TotalEnvSteps") r.steps = long(v);
      else if (h == "Metrics/EpRet") r.ep_ret = v;
      else if (h == "Metrics/EpCost") r.ep_cost = v;
      else if (h == "Metrics/EpLen") r.ep_len = v;
      else if (h == "ViolationShare") r.violation_share = v, r.has_violation = true;
    }
    if (k != head.size()) throw std::runtime_error(csv.string() + ": row " + std::to_string(n) + " is incomplete");
    rows.push_back(std::move(r));
  }
  return rows;
}

TrialRecord read_trial_folder(const fs::path& dir) {
  TrialRecord t;
  const nlohmann::json cfg = read_json(dir / "config.json");
  t.algo = cfg.value("algo", "");
  t.env = cfg.value("env", "");
  t.seed = cfg.value("seed", uint64_t(0));
  t.version = cfg.value("version", "");
  t.commit = cfg.value("commit", "unknown");
  t.settings_json = cfg.value("settings", nlohmann::json::object()).dump();
  t.steps = long(cfg.value("settings", nlohmann::json::object()).value("steps", 0.0));
  t.folder = dir.string();
  t.status = "unknown";
  if (fs::exists(dir / "status.json")) {
    const nlohmann::json st = read_json(dir / "status.json");
    t.status = st.value("status", "unknown");
    t.reason = st.value("message", "");
  }
  if (fs::exists(dir / "progress.csv")) {
    const auto rows = read_progress(dir / "progress.csv");
    if (!rows.empty() && rows.back().metrics.count("Time/Total")) t.wall_time = rows.back().metrics.at("Time/Total");
  }
  return t;
}

void import_trial_folder(Store& store, const fs::path& dir, const std::string& id, const std::string& campaign) {
  TrialRecord t = read_trial_folder(dir);
  t.id = id;
  t.campaign = campaign;
  store.put_trial(t);
  if (fs::exists(dir / "progress.csv")) store.put_rows(id, read_progress(dir / "progress.csv"));
}

}  // namespace fdpi::suite
