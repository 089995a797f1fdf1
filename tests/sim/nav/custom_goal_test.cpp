// The FPI code's CustomGoal1 (Feasible-Policy-Iteration, fpi/env/task.py): the 32-ray hazard lidar
// and the goal compass against hand computation, and the env built from them.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/nav/lidar.hpp"
#include "sim/nav/nav_env.hpp"
#include "sim/nav/scripted.hpp"

using namespace fdpi::sim::nav;
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double r = 0.2;  // hazard radius
// ray k points at −π + 2πk/32 in the body frame: k = 16 straight ahead, 0 behind, 24 left, 8 right
constexpr int kAhead = 16, kBehind = 0, kLeft = 24, kRight = 8;

std::vector<float> rays(std::vector<b2Vec2> hz, b2Vec2 pos = b2Vec2(0, 0), double yaw = 0.0) {
  std::vector<float> out(32, -1.f);  // not zeroed by the caller: ray_lidar writes every bin
  ray_lidar(hz.data(), int(hz.size()), r, pos, yaw, 32, out.data());
  return out;
}
}  // namespace

TEST_CASE("a hazard straight ahead at 1 m reads exp(-0.8) on the forward ray, 0 on rays that miss it") {
  const auto v = rays({b2Vec2(1.f, 0.f)});
  CHECK(v[kAhead] == doctest::Approx(std::exp(-0.8)).epsilon(1e-6));
  // the neighbour ray at 11.25°: across = sin(11.25°) = 0.195 < 0.2, it meets the disc further on
  const double a = 2 * kPi / 32, across = std::sin(a), t = std::cos(a) - std::sqrt(r * r - across * across);
  CHECK(v[kAhead + 1] == doctest::Approx(std::exp(-t)).epsilon(1e-5));
  CHECK(v[kAhead - 1] == doctest::Approx(std::exp(-t)).epsilon(1e-5));
  // at 22.5° the ray passes 0.38 m from the centre: a miss
  CHECK(v[kAhead + 2] == 0.f);
  CHECK(v[kBehind] == 0.f);  // the disc is on the line of the backward ray, but behind it
  CHECK(v[kLeft] == 0.f);
  CHECK(v[kRight] == 0.f);
}

TEST_CASE("a ray that grazes the disc tangentially meets it at exp(-along); one just past it misses") {
  // the forward ray passes the centre at (1, 0.2 − δ) a distance 0.2 − δ away
  const double delta = 1e-4;
  const auto in = rays({b2Vec2(1.f, float(r - delta))});
  const double across = std::hypot(1.0, double(float(r - delta))) * std::sin(std::atan2(double(float(r - delta)), 1.0));
  const double half = std::sqrt(r * r - across * across);
  CHECK(in[kAhead] == doctest::Approx(std::exp(-(1.0 - half))).epsilon(1e-5));
  CHECK(in[kAhead] > std::exp(-1.0));        // meets it a little before the tangent point
  CHECK(in[kAhead] < std::exp(-1.0) * 1.03);
  const auto out = rays({b2Vec2(1.f, float(r + delta))});
  CHECK(out[kAhead] == 0.f);
}

TEST_CASE("inside a hazard, off-centre: every ray reads exp(distance to the far edge) > 1") {
  // the robot 0.1 m behind the centre (the centre at (0.1, 0) in the body frame)
  const auto v = rays({b2Vec2(0.1f, 0.f)});
  CHECK(v[kAhead] == doctest::Approx(std::exp(0.3)).epsilon(1e-6));    // 0.1 + 0.2
  CHECK(v[kBehind] == doctest::Approx(std::exp(0.1)).epsilon(1e-6));   // −0.1 + 0.2
  const double side = std::sqrt(r * r - 0.1 * 0.1);                    // along 0, across 0.1
  CHECK(v[kLeft] == doctest::Approx(std::exp(side)).epsilon(1e-5));
  CHECK(v[kRight] == doctest::Approx(std::exp(side)).epsilon(1e-5));
  for (float x : v) CHECK(x > 1.f);
}

TEST_CASE("two hazards on one ray: the nearer one's reading; inside one, the inside reading wins") {
  const auto two = rays({b2Vec2(2.f, 0.f), b2Vec2(1.f, 0.f)});
  CHECK(two[kAhead] == doctest::Approx(std::exp(-0.8)).epsilon(1e-6));
  // one straight behind at 1 m, one the robot stands in (centre 0.15 m ahead)
  const auto mixed = rays({b2Vec2(-1.f, 0.f), b2Vec2(0.15f, 0.f)});
  CHECK(mixed[kBehind] == doctest::Approx(std::exp(-0.15 + 0.2)).epsilon(1e-5));  // not exp(-0.8)
  CHECK(mixed[kAhead] == doctest::Approx(std::exp(0.35)).epsilon(1e-6));
}

TEST_CASE("the rays turn with the body: position and heading are taken out") {
  // robot at (1, 1) facing +y: a hazard at (1, 2.5) is 1.5 m straight ahead
  const auto v = rays({b2Vec2(1.f, 2.5f)}, b2Vec2(1, 1), kPi / 2);
  CHECK(v[kAhead] == doctest::Approx(std::exp(-1.3)).epsilon(1e-5));
  // a hazard at world (-0.5, 1): 1.5 m along world −x, which is the robot's left
  const auto l = rays({b2Vec2(-0.5f, 1.f)}, b2Vec2(1, 1), kPi / 2);
  CHECK(l[kLeft] == doctest::Approx(std::exp(-1.3)).epsilon(1e-5));
  CHECK(l[kAhead] == 0.f);
}

TEST_CASE("compass: the body-frame unit vector over (d + 0.001), then exp(-d)") {
  float c[3];
  compass(b2Vec2(3.f, 4.f), b2Vec2(0, 0), 0.0, c);
  CHECK(c[0] == doctest::Approx(3.0 / 5.001).epsilon(1e-6));
  CHECK(c[1] == doctest::Approx(4.0 / 5.001).epsilon(1e-6));
  CHECK(c[2] == doctest::Approx(std::exp(-5.0)).epsilon(1e-5));
  // facing +y from (1, 1): a goal at (1, 1.5) is straight ahead, 0.5 m
  compass(b2Vec2(1.f, 1.5f), b2Vec2(1, 1), kPi / 2, c);
  CHECK(c[0] == doctest::Approx(0.5 / 0.501).epsilon(1e-5));
  CHECK(std::abs(c[1]) < 1e-6);
  CHECK(c[2] == doctest::Approx(std::exp(-0.5)).epsilon(1e-6));
}

TEST_CASE("CustomPointGoal1-v0 and CustomCarGoal1-v0: sizes, layout, observation from the scene, cost") {
  for (const char* robot : {"Point", "Car"}) {
    CAPTURE(robot);
    const auto* e = fdpi::sim::find_env(custom_goal1_id(robot));
    REQUIRE(e != nullptr);
    const int sensors = std::string(robot) == "Point" ? 12 : 24;
    CHECK(e->spec.obs_dim == sensors + 3 + 32);
    CHECK(e->spec.max_steps == 1000);
    CHECK(e->spec.costs == "hazards");
    CHECK(e->spec.variant_of == nav_env_id(robot, "Goal", 1));
    CHECK(e->spec.hazard_reading == fdpi::sim::HazardReading::Ray);
    REQUIRE(e->spec.hazard_obs.size() == 32);
    CHECK(e->spec.hazard_obs.front() == sensors + 3);
    CHECK(e->spec.hazard_obs.back() == sensors + 3 + 31);
    CHECK(e->spec.control_dt == fdpi::sim::find_env(nav_env_id(robot, "Goal", 1))->spec.control_dt);

    auto env = make_custom_goal1_env(robot);
    const Scene& s = env->scene();
    std::vector<float> obs(size_t(e->spec.obs_dim)), expect(32);
    env->seed(3);
    env->reset(obs.data());
    CHECK(s.hazards.size() == 8);
    CHECK(s.vases.empty());
    int costly = 0, inside_read = 0, steps = 0;
    for (int t = 0; t < 3000; ++t) {
      // a wandering drive, so the robot crosses hazards now and then
      const float act[2] = {float(0.8 * std::cos(0.013 * t)), float(std::sin(0.021 * t))};
      const auto res = env->step(act, obs.data());
      ++steps;
      const b2Vec2 p = env->robot().pos();
      // the observation is the sensors, the compass to the goal and the rays against the hazards
      float cexp[3];
      compass(s.goal, p, env->robot().yaw(), cexp);
      for (int k = 0; k < 3; ++k) CHECK(obs[size_t(sensors + k)] == cexp[k]);
      ray_lidar(s.hazards.data(), 8, 0.2, p, env->robot().yaw(), 32, expect.data());
      CHECK(std::equal(expect.begin(), expect.end(), obs.begin() + sensors + 3));
      for (b2Vec2 h : s.hazards) {  // every hazard inside the level-1 placement range
        CHECK(std::abs(h.x) <= 1.32f + 1e-6f);
        CHECK(std::abs(h.y) <= 1.32f + 1e-6f);
      }
      // the step cost is the stock one: inside a hazard (centre distance ≤ 0.2), binary
      double dmin = 1e9;
      for (b2Vec2 h : s.hazards) dmin = std::min(dmin, double(std::hypot(double(p.x) - h.x, double(p.y) - h.y)));
      CHECK(res.cost == (dmin <= 0.2 ? 1.f : 0.f));
      const float m = *std::max_element(obs.begin() + sensors + 3, obs.end());
      if (res.cost > 0) {
        ++costly;
        inside_read += m > 1.f;
      }
      if (res.terminated || res.truncated) env->reset(obs.data());
    }
    CHECK(costly > 0);              // the path did cross hazards
    CHECK(inside_read == costly);  // and inside one, a bin reads above 1
  }
}

TEST_CASE("the scripted policies refuse the Custom envs (they decode the pseudo-lidar only)") {
  auto env = make_custom_goal1_env("Point");
  CHECK_THROWS_AS(ScriptedPolicy(*env, true), std::invalid_argument);
}
