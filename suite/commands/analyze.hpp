// The instruments of `fdpi analyze` (analyze.cpp lists them), one file each, and what they
// share. The computations live beside the learners (rl/analysis/) and the statistics in
// suite/score/; these files read run folders, parse options and print.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "rl/analysis/rollouts.hpp"
#include "suite/run_folder.hpp"

namespace fdpi::suite::analyze {

int random_walk(const std::vector<std::string>& argv);
int feasibility(const std::vector<std::string>& argv);
int violation(const std::vector<std::string>& argv);
int trajectories(const std::vector<std::string>& argv);
int g_fit(const std::vector<std::string>& argv);
int cost_fit(const std::vector<std::string>& argv);
int paradox(const std::vector<std::string>& argv);

// a comma-separated list of finite numbers, at least one; a UsageError naming the option
std::vector<double> parse_list(const std::string& s, const std::string& what);

// rl::analysis::roll_out, with a UsageError naming --tail when it would leave nothing
rl::analysis::Rollouts rollouts(const std::string& env_id, rl::OffPolicyAlgorithm<float>* algo, long states, int tail,
                                uint64_t seed, bool det, double gamma_c);
inline rl::analysis::Rollouts rollouts(LoadedRun& run, long states, int tail, uint64_t seed, bool det, double gamma_c) {
  return rollouts(run.info.env, run.algo.get(), states, tail, seed, det, gamma_c);
}

}  // namespace fdpi::suite::analyze
