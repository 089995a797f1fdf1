// Memory estimates shared by everything that builds envs (trials, the Python module).
#pragma once

namespace fdpi::sim {

// about how much memory n envs take: a world, its scratch and its action log, 4 MiB each
// (an upper bound: a navigation world with its Box2D bodies is well under 1 MiB)
inline double env_memory_bytes(double num_envs) { return num_envs * 4.0 * 1024 * 1024; }

// the memory the machine has available now (MemAvailable of /proc/meminfo), bytes; 0 when unknown
double available_memory_bytes();

}  // namespace fdpi::sim
