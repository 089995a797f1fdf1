// fdpi status DIR...: what each run folder holds (a "running" trial whose process is gone
// shows as interrupted). fdpi algos: the algorithms with every setting, its default, its
// range and its meaning.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "rl/algo/registry.hpp"
#include "rl/train/trial_settings.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
using rl::Settings;

int cmd_algos(const std::vector<std::string>& argv) {
  const Args args(argv, {}, {}, "fdpi algos");
  for (const auto& a : rl::algorithms()) {
    std::printf("%s: %s\n", a.id.c_str(), a.summary.c_str());
    const Settings s = rl::trial_settings(a.id);
    for (const auto& [k, v] : s.values())
      std::printf("    %-18s %-10g %-26s %s\n", k.c_str(), v, s.range(k).text().c_str(), s.docs().at(k).c_str());
  }
  return 0;
}

int cmd_status(const std::vector<std::string>& argv) {
  if (argv.empty()) throw UsageError("fdpi status: name one or more run folders");
  int rc = 0;
  for (const auto& out : argv) {
    const fs::path dir(out);
    if (!fs::exists(dir / "config.json")) {
      std::printf("%-40s missing (no config.json)\n", out.c_str());
      rc = 1;
      continue;
    }
    std::string status = "unknown", msg;
    nlohmann::json st;
    if (fs::exists(dir / "status.json")) {
      st = read_json(dir / "status.json");
      status = st.value("status", "unknown");
      msg = st.value("message", "");
    }
    if (status == "running" && !run_dir_locked(dir)) {
      status = "interrupted";
      msg = "its process (pid " + std::to_string(st.value("pid", 0L)) + " on " + st.value("host", std::string("?")) +
            ") is gone; fdpi run --resume continues it";
    }
    long rows = -1;
    {
      std::ifstream f(dir / "progress.csv");
      std::string line;
      while (std::getline(f, line)) ++rows;
    }
    std::printf("%-40s %-12s rows %ld%s%s\n", out.c_str(), status.c_str(), std::max(rows, 0L), msg.empty() ? "" : "  ",
                msg.c_str());
  }
  return rc;
}


}  // namespace fdpi::suite
