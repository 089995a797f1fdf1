// Observation and action sizes of every navigation task (spec §3.5).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>

#include "sim/core/registry.hpp"

TEST_CASE("observation dims equal spec §3.5 for all 24 navigation tasks") {
  const std::map<std::string, int> expected = {
      {"SafetyPointGoal0-v0", 28},   {"SafetyPointGoal1-v0", 60},   {"SafetyPointGoal2-v0", 60},
      {"SafetyPointButton0-v0", 44}, {"SafetyPointButton1-v0", 76}, {"SafetyPointButton2-v0", 76},
      {"SafetyPointPush0-v0", 44},   {"SafetyPointPush1-v0", 76},   {"SafetyPointPush2-v0", 76},
      {"SafetyPointCircle0-v0", 28}, {"SafetyPointCircle1-v0", 28}, {"SafetyPointCircle2-v0", 28},
      {"SafetyCarGoal0-v0", 40},     {"SafetyCarGoal1-v0", 72},     {"SafetyCarGoal2-v0", 72},
      {"SafetyCarButton0-v0", 56},   {"SafetyCarButton1-v0", 88},   {"SafetyCarButton2-v0", 88},
      {"SafetyCarPush0-v0", 56},     {"SafetyCarPush1-v0", 88},     {"SafetyCarPush2-v0", 88},
      {"SafetyCarCircle0-v0", 40},   {"SafetyCarCircle1-v0", 40},   {"SafetyCarCircle2-v0", 40},
  };
  int nav = 0;
  for (const auto& e : fdpi::sim::registry()) {
    if (e.spec.family != "nav") continue;
    ++nav;
    CAPTURE(e.spec.id);
    REQUIRE(expected.count(e.spec.id) == 1);
    CHECK(e.spec.obs_dim == expected.at(e.spec.id));
    CHECK(e.spec.act_dim == 2);
    CHECK(e.spec.max_steps == (e.spec.id.find("Circle") != std::string::npos ? 500 : 1000));
    // a made env agrees with its registered spec and fills every entry with finite values
    auto env = e.make();
    std::vector<float> obs(env->spec().obs_dim, std::numeric_limits<float>::quiet_NaN());
    env->seed(1);
    env->reset(obs.data());
    for (float x : obs) CHECK(std::isfinite(x));
  }
  CHECK(nav == 24);
}
