// Every setting of a trial of one algorithm: the algorithm's own, its trainer's, and the
// checkpoint settings every trainer shares (what `fdpi algos` lists and `--set` accepts).
#pragma once
#include <string>

#include "rl/algo/settings.hpp"

namespace fdpi::rl {

Settings trial_settings(const std::string& algo);

}  // namespace fdpi::rl
