// Observation and action sizes of every navigation task (spec §3.5).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>

#include <algorithm>

#include "sim/core/registry.hpp"
#include "sim/nav/nav_env.hpp"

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
    if (e.spec.family != "nav" || !e.spec.variant_of.empty()) continue;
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

TEST_CASE("nearest-hazard variants: the original observation plus its largest hazard bin, same dynamics") {
  int variants = 0;
  for (const auto& e : fdpi::sim::registry()) {
    if (e.spec.id.find("Nearest") == std::string::npos) continue;
    ++variants;
    CAPTURE(e.spec.id);
    const fdpi::sim::RegistryEntry* base = fdpi::sim::find_env(e.spec.variant_of);
    REQUIRE(base != nullptr);
    CHECK(e.spec.id == e.spec.variant_of.substr(0, e.spec.variant_of.size() - 3) + "Nearest-v0");
    CHECK(e.spec.obs_dim == base->spec.obs_dim + 1);
    CHECK(e.spec.hazard_obs == base->spec.hazard_obs);
    REQUIRE(!e.spec.hazard_obs.empty());
    auto a = e.make(), b = base->make();
    const int n = base->spec.obs_dim;
    std::vector<float> xa(size_t(n) + 1), xb(static_cast<size_t>(n)), act = {0.6f, -0.3f};
    a->seed(7);
    b->seed(7);
    a->reset(xa.data());
    b->reset(xb.data());
    double seen_max = 0;
    for (int t = 0; t < 300; ++t) {
      act[1] = float(std::sin(0.05 * t));  // a turning path, so the hazards pass through the bins
      const auto ra = a->step(act.data(), xa.data());
      const auto rb = b->step(act.data(), xb.data());
      REQUIRE(std::equal(xb.begin(), xb.end(), xa.begin()));  // the original entries, bit for bit
      CHECK(ra.reward == rb.reward);
      CHECK(ra.cost == rb.cost);
      float m = 0;
      for (int j : e.spec.hazard_obs) m = std::max(m, xb[size_t(j)]);
      CHECK(xa[size_t(n)] == m);
      seen_max = std::max(seen_max, double(m));
      if (rb.terminated || rb.truncated) break;
    }
    CHECK(seen_max > 0);  // a hazard was in lidar range at some point: the feature is not trivially 0
  }
  CHECK(variants == 12);
  CHECK_THROWS_AS(fdpi::sim::nav::make_nav_env("Point", "Circle", 1, true), std::invalid_argument);
}
