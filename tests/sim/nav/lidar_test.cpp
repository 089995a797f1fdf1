// Pseudo-lidar (spec §1.6): bins, linear readings, aliasing, body frames of Point and Car.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim/nav/lidar.hpp"
#include "sim/nav/nav_env.hpp"

using namespace fdpi::sim::nav;
constexpr double kPi = std::numbers::pi;
constexpr double kBin = 2 * kPi / 16;

static b2Vec2 polar(double r, double a) { return b2Vec2(float(r * std::cos(a)), float(r * std::sin(a))); }

TEST_CASE("an object in the middle of bin 2 at 1.5 m reads 0.5 there and 0.25 in both neighbours") {
  float bins[16] = {};
  const b2Vec2 p = polar(1.5, 2.5 * kBin);
  pseudo_lidar(&p, 1, b2Vec2(0, 0), 0.0, 3.0, bins);
  CHECK(bins[2] == doctest::Approx(0.5).epsilon(1e-5));
  CHECK(bins[3] == doctest::Approx(0.25).epsilon(1e-4));  // a = 0.5
  CHECK(bins[1] == doctest::Approx(0.25).epsilon(1e-4));
  for (int i : {0, 4, 5, 8, 15}) CHECK(bins[i] == 0.f);
}

TEST_CASE("aliasing weights follow the position inside the bin, wrapping at bin 15") {
  float bins[16] = {};
  // 3/4 of the way through bin 15, 0.6 m away: reading 0.8, a = 0.75
  const b2Vec2 p = polar(0.6, 15.75 * kBin);
  pseudo_lidar(&p, 1, b2Vec2(0, 0), 0.0, 3.0, bins);
  CHECK(bins[15] == doctest::Approx(0.8).epsilon(1e-4));
  CHECK(bins[0] == doctest::Approx(0.75 * 0.8).epsilon(1e-3));   // up-neighbour wraps to 0
  CHECK(bins[14] == doctest::Approx(0.25 * 0.8).epsilon(1e-3));
}

TEST_CASE("the closest object wins a bin; beyond max_dist reads 0") {
  float bins[16] = {};
  const b2Vec2 pts[3] = {polar(2.0, 0.5 * kBin), polar(1.0, 0.5 * kBin), polar(3.5, 8.5 * kBin)};
  pseudo_lidar(pts, 3, b2Vec2(0, 0), 0.0, 3.0, bins);
  CHECK(bins[0] == doctest::Approx(2.0 / 3.0).epsilon(1e-5));
  CHECK(bins[8] == 0.f);
}

TEST_CASE("the frame is the body frame: offsets and headings are taken out") {
  float bins[16] = {};
  // agent at (1, 1) facing +y (yaw π/2): a point at (1, 2) is straight ahead, angle 0
  const b2Vec2 p(1.f, 2.f + 1e-4f);
  const b2Vec2 q = p;
  pseudo_lidar(&q, 1, b2Vec2(1, 1), kPi / 2, 3.0, bins);
  // angle just below 0 wraps to bin 15 or sits at 0 exactly; either way the reading is 2/3
  CHECK(std::max(bins[0], bins[15]) == doctest::Approx(2.0 / 3.0).epsilon(1e-3));
  // a point to the agent's left (world −x) is at +90°: bin 4
  float left[16] = {};
  const b2Vec2 l = b2Vec2(1, 1) + polar(1.2, kPi / 2 + kPi / 2 + 0.01);
  pseudo_lidar(&l, 1, b2Vec2(1, 1), kPi / 2, 3.0, left);
  CHECK(left[4] == doctest::Approx(0.6).epsilon(1e-3));
}

TEST_CASE("Point and Car see the goal in their own body frames") {
  for (const char* robot : {"Point", "Car"}) {
    CAPTURE(robot);
    auto env = make_nav_env(robot, "Goal", 0);
    env->seed(4);
    std::vector<float> obs(env->spec().obs_dim);
    env->reset(obs.data());
    env->place_agent(b2Vec2(0, 0), 0.0);
    // put the goal 1.5 m along the robot's forward direction (Point: body +x at 0°;
    // Car: body −y, i.e. 270° in its body frame), nudged into the middle of a bin
    const double fwd = std::string(robot) == "Car" ? 1.5 * kPi : 0.0;
    env->mutable_scene().goal = polar(1.5, fwd + 0.5 * kBin);
    env->write_obs(obs.data());
    const int s = env->robot().sensor_dim();
    const int bin = std::string(robot) == "Car" ? 12 : 0;
    CHECK(obs[s + bin] == doctest::Approx(0.5).epsilon(1e-4));
    CHECK(obs[s + (bin + 1) % 16] == doctest::Approx(0.25).epsilon(1e-3));
  }
}
