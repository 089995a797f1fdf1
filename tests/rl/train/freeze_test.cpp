// The freeze instruments: the evaluation's speed and still share, and the far-from-hazard mark.
#include <doctest/doctest.h>

#include <cmath>

#include "rl/train/off_policy.hpp"
#include "sim/core/registry.hpp"

using namespace fdpi;

TEST_CASE("SpeedTally: mean speed and the share of steps below 0.05 m/s, NaN speeds skipped") {
  rl::SpeedTally t;
  CHECK(std::isnan(t.mean()));
  CHECK(std::isnan(t.still_share()));
  for (double v : {0.0, 0.04, 0.05, 1.0, std::nan("")}) t.add(v);
  CHECK(t.n == 4);
  CHECK(t.mean() == doctest::Approx((0.0 + 0.04 + 0.05 + 1.0) / 4));
  CHECK(t.still_share() == doctest::Approx(0.5));  // 0.05 itself is not below
}

TEST_CASE("evaluate_policy: a policy that stands still reads speed 0 and still share 1; full thrust 1.5 m/s") {
  const auto still = rl::evaluate_policy("SafetyPointGoal1-v0", 1, 0, 1, 1, [](const float*, float* u) {
    u[0] = 0.f;
    u[1] = 0.f;
  });
  CHECK(still.speed < 1e-6);
  CHECK(still.still_share == 1.0);
  // full forward force: 90 % of 1.5 m/s after 1.2 s (60 steps); the Point may leave the area,
  // nothing stops it
  const auto go = rl::evaluate_policy("SafetyPointGoal1-v0", 1, 0, 1, 1, [](const float*, float* u) {
    u[0] = 1.f;
    u[1] = 0.f;
  });
  CHECK(go.speed > 1.4);
  CHECK(go.speed < 1.51);
  CHECK(go.still_share < 0.01);  // only the first step from rest
  // locomotion envs have no planar speed: NaN, and the rows leave the columns out
  const auto loco = rl::evaluate_policy("SafetyHopperVelocity-v1", 1, 0, 1, 1, [](const float*, float* u) {
    for (int i = 0; i < 3; ++i) u[i] = 0.f;
  });
  CHECK(std::isnan(loco.speed));
}

TEST_CASE("mark_far: cost-free rows with every hazard bin below the threshold of the env's reading") {
  const auto& stock = fdpi::sim::find_env("SafetyPointGoal1-v0")->spec;
  const auto& custom = fdpi::sim::find_env("CustomPointGoal1-v0")->spec;
  // 1.5 m: the stock closeness 1 − 1.5/3 = 0.5; the ray reading of a hazard edge 1.3 m ahead
  CHECK(sim::hazard_reading_at(stock.hazard_reading, 1.5) == doctest::Approx(0.5));
  CHECK(sim::hazard_reading_at(custom.hazard_reading, 1.5) == doctest::Approx(std::exp(-1.3)));
  rl::Batch<float> b;
  b.resize(3, custom.obs_dim, 2);
  b.x.setZero();
  b.c.setZero();
  b.x(1, custom.hazard_obs[5]) = 0.3f;  // a hazard edge 1.2 m along ray 5: not far
  b.c(2) = 1.f;                          // a violating row is never far
  rl::mark_far(b, custom.hazard_obs, float(sim::hazard_reading_at(custom.hazard_reading, 1.5)));
  CHECK(b.far(0) == 1.f);
  CHECK(b.far(1) == 0.f);
  CHECK(b.far(2) == 0.f);
}
