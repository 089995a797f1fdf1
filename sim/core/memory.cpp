#include "sim/core/memory.hpp"

#include <fstream>
#include <string>

namespace fdpi::sim {

double available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string key, unit;
  double kb = 0;
  while (f >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return 0;
}

}  // namespace fdpi::sim
