// Every setting of a trial of one algorithm: the algorithm's own, its trainer's, and the
// checkpoint settings every trainer shares (what `fdpi algos` lists and `--set` accepts).
#pragma once
#include <string>

#include "rl/algo/settings.hpp"
#include "sim/core/memory.hpp"

namespace fdpi::rl {

Settings trial_settings(const std::string& algo);

// about how much memory a trial of `algo` with settings s needs on an env with these
// sizes: replay, networks (parameters, gradients, Adam moments, targets, activations),
// rollouts and envs; `detail` lists the parts in words
double trial_memory_bytes(const std::string& algo, int obs_dim, int act_dim, const Settings& s, std::string& detail);
// the memory the machine has available now (MemAvailable), bytes; 0 when unknown
using sim::available_memory_bytes;

}  // namespace fdpi::rl
