#include "suite/run_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>

#include "rl/algo/registry.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"
#include "suite/args.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  try {
    return nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw UsageError(p.string() + " is not valid JSON (" + std::string(e.what()).substr(0, 200) + ")");
  }
}

namespace {
const nlohmann::json& json_field(const nlohmann::json& obj, const std::string& key, const std::string& file,
                                 const std::string& where, const char* want) {
  const std::string name = where.empty() ? key : where + "." + key;
  if (!obj.is_object()) throw UsageError(file + ": " + (where.empty() ? "the top level" : where) + " must be an object");
  const auto it = obj.find(key);
  if (it == obj.end()) throw UsageError(file + ": " + name + " is missing (" + want + ")");
  return *it;
}
[[noreturn]] void json_wrong(const nlohmann::json& v, const std::string& key, const std::string& file,
                             const std::string& where, const char* want) {
  const std::string name = where.empty() ? key : where + "." + key;
  std::string got = v.dump();
  if (got.size() > 40) got = got.substr(0, 40) + "...";
  throw UsageError(file + ": " + name + " must be " + want + ", got " + got);
}
}  // namespace

std::string json_string(const nlohmann::json& obj, const std::string& key, const std::string& file,
                        const std::string& where) {
  const char* want = "a string";
  const nlohmann::json& v = json_field(obj, key, file, where, want);
  if (!v.is_string()) json_wrong(v, key, file, where, want);
  return v.get<std::string>();
}

double json_number(const nlohmann::json& obj, const std::string& key, const std::string& file,
                   const std::string& where) {
  const char* want = "a finite number";
  const nlohmann::json& v = json_field(obj, key, file, where, want);
  if (!v.is_number() || !std::isfinite(v.get<double>())) json_wrong(v, key, file, where, want);
  return v.get<double>();
}

uint64_t json_uint(const nlohmann::json& obj, const std::string& key, const std::string& file,
                   const std::string& where) {
  const char* want = "a whole number >= 0";
  const nlohmann::json& v = json_field(obj, key, file, where, want);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0)) json_wrong(v, key, file, where, want);
  return v.get<uint64_t>();
}

std::string exact(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[40];
  const float f = float(v);
  const auto r = double(f) == v ? std::to_chars(b, b + sizeof b, f) : std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

std::string hms(double s) {
  char b[32];
  if (s < 60) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 3600) std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

RunInfo read_run(const fs::path& dir) {
  if (!fs::exists(dir / "config.json")) throw UsageError(dir.string() + " holds no trial (no config.json)");
  const nlohmann::json cfg = read_json(dir / "config.json");
  RunInfo r;
  const std::string file = (dir / "config.json").string();
  r.algo = json_string(cfg, "algo", file);
  r.env = json_string(cfg, "env", file);
  r.seed = json_uint(cfg, "seed", file);
  r.commit = cfg.contains("commit") ? json_string(cfg, "commit", file) : "unknown";
  if (!cfg.contains("settings") || !cfg["settings"].is_object()) throw UsageError(file + ": settings must be an object");
  try {
    r.settings = rl::trial_settings(r.algo);
    for (const auto& [k, v] : cfg.at("settings").items()) {
      if (!r.settings.has(k)) continue;  // a setting of an older version: not used by this binary
      r.settings.set_value(k, json_number(cfg["settings"], k, file, "settings"), r.algo);
    }
  } catch (const UsageError&) {
    throw;
  } catch (const std::exception& e) {
    throw UsageError((dir / "config.json").string() + " cannot be read back: " + e.what());
  }
  return r;
}

std::string trial_state(const fs::path& dir, std::string& commit, std::string& reason) {
  if (!fs::exists(dir / "config.json")) return "missing";
  commit = read_json(dir / "config.json").value("commit", std::string("unknown"));
  if (!fs::exists(dir / "status.json")) return "interrupted";
  const nlohmann::json st = read_json(dir / "status.json");
  const std::string s = st.value("status", "");
  reason = st.value("message", "");
  if (s == "finished") return "finished";
  if (s == "failed") return "failed";
  // running or interrupted: is the lock held?
  return run_dir_locked(dir) ? "running" : "interrupted";
}

bool run_dir_locked(const fs::path& dir) {
  const int fd = ::open((dir / ".lock").c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  if (!locked) ::flock(fd, LOCK_UN);
  ::close(fd);
  return locked;
}

void load_params(const fs::path& dir, const std::vector<std::pair<std::string, rl::nn::ParamVec<float>*>>& params) {
  const fs::path p = dir / "checkpoint.bin";
  std::ifstream f(p, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + p.string() + " (the trial has not finished?)");
  std::map<std::string, std::vector<float>> found;
  for (;;) {
    uint64_t len = 0, n = 0;
    if (!f.read(reinterpret_cast<char*>(&len), sizeof len)) break;
    if (len > 4096) throw std::runtime_error(p.string() + " is malformed");
    std::string name(len, '\0');
    f.read(name.data(), std::streamsize(len));
    f.read(reinterpret_cast<char*>(&n), sizeof n);
    if (!f || n > (1ull << 34)) throw std::runtime_error(p.string() + " is malformed");
    std::vector<float> v(n);
    if (!f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(float))))
      throw std::runtime_error(p.string() + " is truncated");
    found[name] = std::move(v);
  }
  for (auto& [name, vec] : params) {
    const auto it = found.find(name);
    if (it == found.end()) throw std::runtime_error(p.string() + " has no parameter vector '" + name + "'");
    if (it->second.size() != vec->size())
      throw std::runtime_error(p.string() + ": '" + name + "' holds " + std::to_string(it->second.size()) +
                               " values where the settings give " + std::to_string(vec->size()));
    std::memcpy(vec->data(), it->second.data(), vec->size() * sizeof(float));
  }
}

void load_learner(LoadedRun& r, const fs::path& dir, const std::string& cmd, bool snapshot, bool replay) {
  r.info = read_run(dir);
  if (rl::is_on_policy(r.info.algo) || rl::is_fcsrl(r.info.algo))
    throw UsageError(cmd + ": " + dir.string() + " is a " + r.info.algo + " trial; this needs SAC-FPI or SAC-FDPI");
  const sim::RegistryEntry* e = sim::find_env(r.info.env);
  if (!e) sim::make_env(r.info.env);
  r.spec = &e->spec;
  Eigen::setNbThreads(1);
  r.algo = rl::make_algorithm(r.info.algo, r.spec->obs_dim, r.spec->act_dim, r.info.settings, 1);
  if (!snapshot) {
    if (!fs::exists(dir / "checkpoint.bin"))
      throw UsageError(cmd + ": " + dir.string() + " has no final parameters (checkpoint.bin): the trial has not "
                       "finished; --snapshot analyses its newest state checkpoint instead");
    load_params(dir, r.algo->parameters());
    return;
  }
  // the trainer's whole state as the resume reads it
  // (checked before the store exists: its constructor would create the folder)
  if (!fs::exists(dir / "state" / "checkpoint.bin") && !fs::exists(dir / "state" / "checkpoint.prev.bin"))
    throw UsageError(cmd + ": " + (dir / "state").string() + " holds no state checkpoint");
  rl::TrialStore store(dir / "state");
  std::string note;
  const auto payload = store.load(note);
  if (!note.empty()) std::fprintf(stderr, "warning: %s\n", note.c_str());
  r.trainer = std::make_unique<rl::OffPolicyTrainer>(r.info.env, *r.algo, r.info.settings, r.info.seed);
  sim::StateIO in(*payload);
  store.read_position(in);
  uint64_t csv_bytes = 0;
  in.val("csv.bytes", csv_bytes);
  r.trainer->persist(in);
  if (!in.at_end()) throw sim::StateError("checkpoint has data the code does not read (another version?)");
  if (replay) {
    // read-only: a missing replay log is rebuilt in memory, the folder is left as it is
    store.restore_ring(*r.trainer->replay(), r.trainer->resimulator(), false);
    if (!store.restore_note().empty()) std::printf("%s\n", store.restore_note().c_str());
  }
  r.at_step = r.trainer->steps();
  if (!replay) r.trainer.reset();
  std::printf("%s: the state checkpoint at sample %ld of %.0f (not the final policy)\n", dir.c_str(), r.at_step,
              double(r.info.settings["steps"]));
}

}  // namespace fdpi::suite
