// Algorithm registry: id → settings (with defaults) and factory.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/algo/fcsrl.hpp"
#include "rl/algo/policy_gradient.hpp"

namespace fdpi::rl {

struct AlgoInfo {
  std::string id;
  std::string summary;
};

const std::vector<AlgoInfo>& algorithms();
// the algorithm's settings with their defaults (throws UnknownSetting for an unknown id)
Settings algo_settings(const std::string& id);
std::unique_ptr<OffPolicyAlgorithm<float>> make_algorithm(const std::string& id, int obs_dim, int act_dim,
                                                          const Settings& s, uint64_t seed);
// the OmniSafe on-policy family (PPO, PPO-Lag, …): its own trainer
bool is_on_policy(const std::string& id);
std::unique_ptr<OnPolicyAlgorithm<float>> make_on_policy_algorithm(const std::string& id, int obs_dim, int act_dim,
                                                                   const Settings& s, uint64_t seed);
// FCSRL (TD3-Lag with the representation losses): its own trainer
bool is_fcsrl(const std::string& id);
std::unique_ptr<Fcsrl<float>> make_fcsrl(int obs_dim, int act_dim, const Settings& s, uint64_t seed);

}  // namespace fdpi::rl
