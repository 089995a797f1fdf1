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

#include "rl/train/trial_settings.hpp"
#include "suite/args.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  if (!f) throw std::runtime_error("cannot read " + p.string());
  try {
    return nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(p.string() + " is not valid JSON: " + e.what());
  }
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

RunInfo read_run(const fs::path& dir) {
  if (!fs::exists(dir / "config.json")) throw UsageError(dir.string() + " holds no trial (no config.json)");
  const nlohmann::json cfg = read_json(dir / "config.json");
  RunInfo r;
  try {
    r.algo = cfg.at("algo").get<std::string>();
    r.env = cfg.at("env").get<std::string>();
    r.seed = cfg.at("seed").get<uint64_t>();
    r.commit = cfg.value("commit", std::string("unknown"));
    r.settings = rl::trial_settings(r.algo);
    for (const auto& [k, v] : cfg.at("settings").items()) {
      if (!r.settings.has(k)) continue;  // a setting of an older version: not used by this binary
      r.settings.set_value(k, v.get<double>(), r.algo);
    }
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

}  // namespace fdpi::suite
