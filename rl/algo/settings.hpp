// Named numeric hyperparameters with defaults; `--set key=value` overrides are checked
// against the algorithm's own keys.
#pragma once
#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

namespace fdpi::rl {

struct UnknownSetting : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class Settings {
 public:
  Settings() = default;
  // declare a key with its default and meaning
  Settings& def(const std::string& key, double value, const std::string& doc) {
    values_[key] = value;
    docs_[key] = doc;
    return *this;
  }
  // (string_view lookups: reading a setting never allocates, whatever the key's length)
  double operator[](std::string_view key) const {
    const auto it = values_.find(key);
    if (it == values_.end()) throw UnknownSetting("internal: setting '" + std::string(key) + "' not declared");
    return it->second;
  }
  int integer(std::string_view key) const { return int((*this)[key]); }
  bool flag(std::string_view key) const { return (*this)[key] != 0.0; }
  bool has(std::string_view key) const { return values_.find(key) != values_.end(); }
  // "key=value"; unknown keys and malformed values are refused, naming what is accepted
  void set(const std::string& assignment, const std::string& owner) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
      throw UnknownSetting("--set expects key=value, got '" + assignment + "'");
    const std::string key = assignment.substr(0, eq), val = assignment.substr(eq + 1);
    if (!values_.count(key)) {
      std::string keys;
      for (const auto& [k, v] : values_) keys += (keys.empty() ? "" : ", ") + k;
      throw UnknownSetting("unknown setting '" + key + "' for " + owner + " (accepted: " + keys + ")");
    }
    char* end = nullptr;
    const double v = std::strtod(val.c_str(), &end);
    if (val.empty() || *end != '\0' || !std::isfinite(v))
      throw UnknownSetting("setting '" + key + "' needs a finite number, got '" + val + "'");
    values_[key] = v;
  }
  // a value read back from a run folder's config.json (a declared key)
  void set_value(const std::string& key, double v, const std::string& owner) {
    if (!values_.count(key)) throw UnknownSetting("unknown setting '" + key + "' for " + owner);
    values_[key] = v;
  }
  const std::map<std::string, double, std::less<>>& values() const { return values_; }
  const std::map<std::string, std::string, std::less<>>& docs() const { return docs_; }

 private:
  std::map<std::string, double, std::less<>> values_;
  std::map<std::string, std::string, std::less<>> docs_;
};

}  // namespace fdpi::rl
