// Command-line arguments: `--name value` options and `--flag` switches, checked
// against what a subcommand accepts. Every problem is a UsageError (exit 2).
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdpi::suite {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  // options take a value, flags do not; anything else is refused
  Args(const std::vector<std::string>& argv, const std::set<std::string>& options,
       const std::set<std::string>& flags, const std::string& command);

  bool has(const std::string& name) const { return values_.count(name) || flags_.count(name); }
  std::string str(const std::string& name, const std::string& fallback) const;
  std::string required(const std::string& name) const;
  // integers in [lo, hi]
  int64_t integer(const std::string& name, int64_t fallback, int64_t lo, int64_t hi) const;
  uint64_t seed(const std::string& name, uint64_t fallback) const;

 private:
  std::string command_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

}  // namespace fdpi::suite
