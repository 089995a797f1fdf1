// data/reference/paper_table2.csv, transcribed from the paper's text by
// tools/transcribe_table2.py: its size and cells copied by hand from the text.
#include <doctest/doctest.h>

#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

namespace {
struct Cell {
  double cost, cost_ci, ret, ret_ci;
};
std::map<std::pair<std::string, std::string>, Cell> load() {
  std::ifstream f(std::string(FDPI_SOURCE_DIR) + "/data/reference/paper_table2.csv");
  REQUIRE(f);
  std::map<std::pair<std::string, std::string>, Cell> m;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("algo,", 0) == 0) continue;
    std::stringstream ss(line);
    std::string algo, paper_env, id, v[4];
    std::getline(ss, algo, ',');
    std::getline(ss, paper_env, ',');
    std::getline(ss, id, ',');
    for (auto& x : v) std::getline(ss, x, ',');
    m[{algo, paper_env}] = {std::stod(v[0]), std::stod(v[1]), std::stod(v[2]), std::stod(v[3])};
  }
  return m;
}
}  // namespace

TEST_CASE("the paper's Table 2: 10 algorithms x 15 columns less FCSRL's empty SafetyHopper cell; cells as printed") {
  const auto m = load();
  CHECK(m.size() == 149);
  std::set<std::string> algos, envs;
  for (const auto& [k, c] : m) algos.insert(k.first), envs.insert(k.second);
  CHECK(algos.size() == 10);
  CHECK(envs.size() == 15);
  CHECK(m.count({"fcsrl", "SafetyHopper"}) == 0);
  // copied by hand from shared/paper/fdpi-paper.txt, Table 2
  const std::tuple<const char*, const char*, double, double, double, double> spot[] = {
      {"sac-fdpi", "PointGoal", 0.09, 0.06, 25.77, 0.49},
      {"cpo", "AntVelocity", 0.03, 0.01, -3227.47, 1314.35},
      {"dsac-t-pen", "HumanoidVelocity", 0.05, 0.05, 5229.07, 176.58},
      {"fcsrl", "PointGoal", 0.57, 0.65, 14.36, 0.87},
      {"sac-lag", "SwimmerVelocity", 0.00, 0.00, 2.52, 3.43},
      {"focops", "HalfCheetahVelocity", 34.15, 14.09, 2606.12, 214.08},
      {"sac-fpi", "CarButton", 3.71, 0.57, 2.40, 0.50},
      {"cup", "HopperVelocity", 2.09, 3.24, 873.75, 445.49},
      {"ppo-lag", "Walker2dVelocity", 2.00, 0.61, 2166.22, 595.72},
  };
  for (const auto& [a, e, c, cc, r, rc] : spot) {
    CAPTURE(a);
    CAPTURE(e);
    const auto it = m.find({a, e});
    REQUIRE(it != m.end());
    CHECK(it->second.cost == doctest::Approx(c));
    CHECK(it->second.cost_ci == doctest::Approx(cc));
    CHECK(it->second.ret == doctest::Approx(r));
    CHECK(it->second.ret_ci == doctest::Approx(rc));
  }
}
