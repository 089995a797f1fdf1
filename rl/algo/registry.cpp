#include "rl/algo/registry.hpp"

#include "rl/algo/sac.hpp"

namespace fdpi::rl {

const std::vector<AlgoInfo>& algorithms() {
  static const std::vector<AlgoInfo> list = {
      {"sac", "SAC, unconstrained (spec §12)"},
  };
  return list;
}

static std::string accepted() {
  std::string s;
  for (const auto& a : algorithms()) s += (s.empty() ? "" : ", ") + a.id;
  return s;
}

Settings algo_settings(const std::string& id) {
  if (id == "sac") return sac_settings();
  throw UnknownSetting("unknown algorithm '" + id + "' (accepted: " + accepted() + ")");
}

std::unique_ptr<OffPolicyAlgorithm<float>> make_algorithm(const std::string& id, int obs_dim, int act_dim,
                                                          const Settings& s, uint64_t seed) {
  if (id == "sac") return std::make_unique<Sac<float>>(obs_dim, act_dim, s, seed);
  throw UnknownSetting("unknown algorithm '" + id + "' (accepted: " + accepted() + ")");
}

}  // namespace fdpi::rl
