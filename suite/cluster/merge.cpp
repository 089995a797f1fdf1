#include "suite/cluster/merge.hpp"

#include <cstdio>
#include <map>
#include <unistd.h>

#include "suite/campaign/store.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

struct Copy {
  std::string source;
  TrialRecord trial;
  std::vector<EvalRecord> rows;
};

bool timing(const std::string& column) { return column.rfind("Time/", 0) == 0; }

// the first difference between two copies' results, or "" when they agree
std::string difference(const std::vector<EvalRecord>& a, const std::vector<EvalRecord>& b) {
  if (a.size() != b.size()) return std::to_string(a.size()) + " rows against " + std::to_string(b.size());
  for (size_t r = 0; r < a.size(); ++r) {
    std::map<std::string, double> x, y;
    for (const auto& [k, v] : a[r].metrics) if (!timing(k)) x[k] = v;
    for (const auto& [k, v] : b[r].metrics) if (!timing(k)) y[k] = v;
    if (x.size() != y.size()) return "row " + std::to_string(r) + " has other columns";
    for (const auto& [k, v] : x) {
      const auto it = y.find(k);
      if (it == y.end()) return "row " + std::to_string(r) + " lacks " + k + " in one copy";
      if (it->second != v && !(v != v && it->second != it->second))
        return "row " + std::to_string(r) + " (step " + std::to_string(a[r].steps) + "): " + k + " " + exact(v) + " against " +
               exact(it->second);
    }
  }
  return "";
}

}  // namespace

MergeResult merge_stores(const std::vector<fs::path>& sources, const fs::path& target) {
  MergeResult res;
  std::map<std::string, Copy> best;
  for (const fs::path& src : sources) {
    if (!fs::exists(src)) throw std::runtime_error("no results store " + src.string());
    Store s(src);
    ++res.stores;
    for (const TrialRecord& t : s.trials()) {
      Copy c{src.string(), t, s.rows(t.id)};
      const auto it = best.find(t.id);
      if (it == best.end()) {
        best.emplace(t.id, std::move(c));
        continue;
      }
      Copy& old = it->second;
      const bool fa = old.trial.status == "finished", fb = t.status == "finished";
      if (fa && fb) {
        const std::string d = difference(old.rows, c.rows);
        if (!d.empty())
          throw MergeConflict("trial " + t.algo + " " + t.env + " seed " + std::to_string(t.seed) + " (id " + t.id +
                              ") finished with different results in " + old.source + " and " + c.source + ": " + d);
        ++res.duplicates;
      } else if (fb || (!fa && c.rows.size() > old.rows.size())) {
        old = std::move(c);
        ++res.superseded;
      } else {
        ++res.superseded;
      }
    }
  }
  // into a fresh store beside the target, then renamed over it
  const fs::path tmp = target.string() + ".merge-" + std::to_string(::getpid()) + ".tmp";
  fs::remove(tmp);
  try {
    Store out(tmp);
    for (const auto& [id, c] : best) {
      out.put_trial(c.trial);
      out.put_rows(id, c.rows);
      ++res.trials;
    }
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
  fs::rename(tmp, target);
  return res;
}

}  // namespace fdpi::suite
