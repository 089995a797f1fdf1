// Named numeric hyperparameters with defaults; `--set key=value` overrides are checked
// against the algorithm's own keys.
#pragma once
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace fdpi::rl {

struct UnknownSetting : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// a setting's type and valid values; every declared setting has one, shown by `fdpi algos`
// and checked by every --set before anything is built
struct Range {
  enum class Kind { Int, Real, Flag, Choice } kind = Kind::Real;
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
  std::vector<std::string> names;  // Choice: the accepted names, stored as their index
  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    if (kind == Kind::Flag) return v == 0 || v == 1;
    if (kind == Kind::Choice) return v == std::floor(v) && v >= 0 && v < double(names.size());
    if (kind == Kind::Int && v != std::floor(v)) return false;
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {
    if (kind == Kind::Flag) return "0 or 1";
    if (kind == Kind::Choice) {
      std::string t = "one of ";
      for (size_t i = 0; i < names.size(); ++i) t += (i ? ", " : "") + names[i] + " (" + std::to_string(i) + ")";
      return t;
    }
    auto num = [](double x) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", x);
      return std::string(b);
    };
    return std::string(kind == Kind::Int ? "an integer in " : "a real in ") + (lo_open ? "(" : "[") + num(lo) + ", " +
           num(hi) + (hi_open ? ")" : "]");
  }
};
inline Range make_range(Range::Kind kind, double lo, double hi, bool lo_open = false, bool hi_open = false) {
  Range r;
  r.kind = kind;
  r.lo = lo;
  r.hi = hi;
  r.lo_open = lo_open;
  r.hi_open = hi_open;
  return r;
}
inline Range integer(double lo, double hi) { return make_range(Range::Kind::Int, lo, hi); }
inline Range real(double lo, double hi) { return make_range(Range::Kind::Real, lo, hi); }             // [lo, hi]
inline Range positive(double hi) { return make_range(Range::Kind::Real, 0, hi, true); }               // (0, hi]
inline Range below(double lo, double hi) { return make_range(Range::Kind::Real, lo, hi, false, true); }  // [lo, hi)
inline Range flag() { return make_range(Range::Kind::Flag, 0, 1); }
// one of a few names (--set key=name), stored as the name's index
inline Range choice(std::vector<std::string> names) {
  Range r = make_range(Range::Kind::Choice, 0, double(names.size()) - 1);
  r.names = std::move(names);
  return r;
}

class Settings {
 public:
  Settings() = default;
  // declare a key with its default, meaning and valid values
  Settings& def(const std::string& key, double value, const std::string& doc, Range range) {
    if (!range.contains(value))
      throw std::logic_error("internal: default " + std::to_string(value) + " of '" + key + "' outside " + range.text());
    values_[key] = value;
    docs_[key] = doc;
    ranges_[key] = range;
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
    const auto rg = ranges_.find(key);
    if (rg != ranges_.end() && rg->second.kind == Range::Kind::Choice) {
      const auto& names = rg->second.names;
      for (size_t i = 0; i < names.size(); ++i)
        if (val == names[i] || val == std::to_string(i)) {
          values_[key] = double(i);
          return;
        }
      throw UnknownSetting("setting '" + key + "' = '" + val + "' is not accepted for " + owner + ": it must be " +
                           rg->second.text());
    }
    char* end = nullptr;
    const double v = std::strtod(val.c_str(), &end);
    if (val.empty() || *end != '\0' || !std::isfinite(v))
      throw UnknownSetting("setting '" + key + "' needs a finite number, got '" + val + "'");
    check(key, v, owner);
    values_[key] = v;
  }
  // a value read back from a run folder's config.json (a declared key)
  void set_value(const std::string& key, double v, const std::string& owner) {
    if (!values_.count(key)) throw UnknownSetting("unknown setting '" + key + "' for " + owner);
    check(key, v, owner);
    values_[key] = v;
  }
  const std::map<std::string, double, std::less<>>& values() const { return values_; }
  const std::map<std::string, std::string, std::less<>>& docs() const { return docs_; }
  const Range& range(const std::string& key) const { return ranges_.at(key); }

 private:
  void check(const std::string& key, double v, const std::string& owner) const {
    const auto it = ranges_.find(key);
    if (it != ranges_.end() && !it->second.contains(v)) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", v);
      throw UnknownSetting("setting '" + key + "' = " + b + " is out of range for " + owner + ": it must be " +
                           it->second.text());
    }
  }
  std::map<std::string, double, std::less<>> values_;
  std::map<std::string, std::string, std::less<>> docs_;
  std::map<std::string, Range, std::less<>> ranges_;
};

}  // namespace fdpi::rl
