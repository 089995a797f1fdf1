#include "suite/args.hpp"

#include <cerrno>
#include <cstdlib>

namespace fdpi::suite {

static std::string list(const std::set<std::string>& s, const char* prefix) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ", ") + std::string(prefix) + x;
  return out.empty() ? "none" : out;
}

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& options,
           const std::set<std::string>& flags, const std::string& command)
    : command_(command) {
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0 || a.size() < 3)
      throw UsageError(command + ": unexpected argument '" + a + "' (options: " + list(options, "--") +
                       "; flags: " + list(flags, "--") + ")");
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    if (flags.count(name)) {
      if (inline_value) throw UsageError(command + ": --" + name + " takes no value");
      flags_.insert(name);
    } else if (options.count(name)) {
      if (!inline_value) {
        if (i + 1 >= argv.size()) throw UsageError(command + ": --" + name + " needs a value");
        value = argv[++i];
      }
      if (values_.count(name)) throw UsageError(command + ": --" + name + " given twice");
      values_[name] = value;
    } else {
      throw UsageError(command + ": unknown option '--" + name + "' (options: " + list(options, "--") +
                       "; flags: " + list(flags, "--") + ")");
    }
  }
}

std::string Args::str(const std::string& name, const std::string& fallback) const {
  const auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Args::required(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) throw UsageError(command_ + ": --" + name + " is required");
  return it->second;
}

int64_t Args::integer(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno == ERANGE || v < lo || v > hi)
    throw UsageError(command_ + ": --" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got '" + s + "'");
  return v;
}

uint64_t Args::seed(const std::string& name, uint64_t fallback) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  const std::string& s = it->second;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (s.empty() || s[0] == '-' || *end != '\0' || errno == ERANGE)
    throw UsageError(command_ + ": --" + name + " must be a non-negative integer, got '" + s + "'");
  return v;
}

}  // namespace fdpi::suite
