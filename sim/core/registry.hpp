// Env registry: id -> factory. Simulator families register themselves at start-up.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sim/core/env.hpp"

namespace fdpi::sim {

using EnvFactory = std::function<std::unique_ptr<Env>()>;

struct RegistryEntry {
  EnvSpec spec;
  EnvFactory make;
};

// every registered env, in registration order
const std::vector<RegistryEntry>& registry();
// register an env (called by each family's register function)
void register_env(EnvSpec spec, EnvFactory make);

// Thrown by make_env for an unknown id; the message names the closest ids.
struct UnknownEnv : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

const RegistryEntry* find_env(const std::string& id);
std::unique_ptr<Env> make_env(const std::string& id);
// up to `n` registered ids closest to `id` (edit distance, case-insensitive)
std::vector<std::string> close_matches(const std::string& id, size_t n = 3);

}  // namespace fdpi::sim
