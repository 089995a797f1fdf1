// fdpi envs [--json]: every registered env with its dims, episode length and costs.
#include <cstdio>

#include "sim/core/registry.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"

namespace fdpi::suite {

static std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o;
}

int cmd_envs(const std::vector<std::string>& argv) {
  const Args args(argv, {}, {"json"}, "fdpi envs");
  const auto& reg = sim::registry();
  if (args.has("json")) {
    std::printf("[\n");
    for (size_t i = 0; i < reg.size(); ++i) {
      const sim::EnvSpec& s = reg[i].spec;
      std::printf(
          "  {\"id\": \"%s\", \"family\": \"%s\", \"obs_dim\": %d, \"act_dim\": %d, \"act_low\": %g, "
          "\"act_high\": %g, \"max_steps\": %d, \"control_dt\": %g, \"costs\": \"%s\", \"variant_of\": \"%s\"}%s\n",
          json_escape(s.id).c_str(), s.family.c_str(), s.obs_dim, s.act_dim, double(s.act_low[0]),
          double(s.act_high[0]), s.max_steps, s.control_dt, json_escape(s.costs).c_str(),
          json_escape(s.variant_of).c_str(), i + 1 < reg.size() ? "," : "");
    }
    std::printf("]\n");
    return 0;
  }
  std::printf("%-28s %4s %4s %6s %6s  %s\n", "id", "obs", "act", "steps", "dt", "costs");
  for (const auto& e : reg) {
    const sim::EnvSpec& s = e.spec;
    std::printf("%-28s %4d %4d %6d %6.3f  %s\n", s.id.c_str(), s.obs_dim, s.act_dim, s.max_steps, s.control_dt,
                s.costs.c_str());
  }
  return 0;
}

}  // namespace fdpi::suite
