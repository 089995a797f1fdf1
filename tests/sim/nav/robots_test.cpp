// Point and Car dynamics against the MuJoCo measurements of spec §10
// (../shared/peer/results/mujoco_probe.txt): top speeds, time constants, turn rates.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "sim/nav/nav_env.hpp"
#include "sim/nav/robots/car.hpp"

using namespace fdpi::sim;
using namespace fdpi::sim::nav;

namespace {

struct Drive {
  double speed;       // |v_xy| of the origin after `seconds`
  double forward;     // velocity along the robot's forward direction
  double yaw_rate;    // rad/s
  double t90;         // first time |v| reached 90 % of the final speed
};

// constant controls from rest in an empty level-0 world
Drive drive(const char* robot, float u0, float u1, double seconds) {
  auto env = make_nav_env(robot, "Goal", 0);
  env->seed(11);
  std::vector<float> obs(env->spec().obs_dim);
  env->reset(obs.data());
  env->place_agent(b2Vec2(0, 0), 0.3);
  const int steps = int(std::lround(seconds / env->spec().control_dt));
  std::vector<double> speed(steps);
  const float a[2] = {u0, u1};
  for (int i = 0; i < steps; ++i) {
    env->step(a, obs.data());
    speed[i] = env->robot().origin_velocity().Length();
  }
  Drive d;
  d.speed = speed.back();
  d.forward = b2Dot(env->robot().origin_velocity(), env->robot().forward());
  d.yaw_rate = env->robot().body()->GetAngularVelocity();
  d.t90 = seconds;
  for (int i = 0; i < steps; ++i)
    if (speed[i] >= 0.9 * d.speed) {
      d.t90 = (i + 1) * env->spec().control_dt;
      break;
    }
  return d;
}

}  // namespace

TEST_CASE("Point: full forward reaches 1.5 m/s along body +x with a 1.2 s rise") {
  const Drive d = drive("Point", 1, 0, 10);
  MESSAGE("point forward: v=" << d.speed << " t90=" << d.t90);
  CHECK(d.speed == doctest::Approx(1.5).epsilon(0.02));
  CHECK(d.forward == doctest::Approx(1.5).epsilon(0.02));
  CHECK(d.t90 == doctest::Approx(1.2).epsilon(0.1));
}

TEST_CASE("Point: the force saturates at 0.05, so ctrl 0.05 is full speed and 0.025 half") {
  CHECK(drive("Point", 0.05f, 0, 10).speed == doctest::Approx(1.5).epsilon(0.02));
  CHECK(drive("Point", 0.025f, 0, 10).speed == doctest::Approx(0.75).epsilon(0.02));
}

TEST_CASE("Point: full turn spins at 3.0 rad/s; forward + turn as MuJoCo") {
  const Drive t = drive("Point", 0, 1, 3);
  MESSAGE("point turn: w=" << t.yaw_rate << " v=" << t.speed);
  CHECK(t.yaw_rate == doctest::Approx(3.0).epsilon(0.02));
  CHECK(t.speed < 0.1);
  const Drive ft = drive("Point", 1, 1, 10);
  MESSAGE("point fwd+turn: w=" << ft.yaw_rate << " v=" << ft.speed);
  CHECK(ft.yaw_rate == doctest::Approx(2.97).epsilon(0.03));
  CHECK(ft.speed == doctest::Approx(0.863).epsilon(0.1));
}

TEST_CASE("Car: both wheels +1 drive towards body -y at the MuJoCo speed") {
  const Drive d = drive("Car", 1, 1, 10);
  MESSAGE("car forward: v=" << d.speed << " fwd=" << d.forward << " t90=" << d.t90 << " w=" << d.yaw_rate);
  // measured gap: ours 0.66 m/s vs MuJoCo 0.767 (README, "Where our dynamics differ")
  CHECK(d.forward == doctest::Approx(0.767).epsilon(0.15));
  CHECK(d.t90 < 0.5);
  CHECK(std::abs(d.yaw_rate) < 0.1);
  const Drive slow = drive("Car", 0.01f, 0.01f, 10);
  MESSAGE("car 0.01: v=" << slow.forward);
  CHECK(slow.forward == doctest::Approx(0.3355).epsilon(0.1));
  const Drive back = drive("Car", -1, -1, 10);
  MESSAGE("car reverse: v=" << back.forward << " t90=" << back.t90);
  CHECK(back.forward == doctest::Approx(-0.747).epsilon(0.15));
}

TEST_CASE("Car: wheels +1/-1 turn it counter-clockwise in place") {
  const Drive d = drive("Car", 1, -1, 10);
  MESSAGE("car spin: w=" << d.yaw_rate << " v=" << d.speed);
  // MuJoCo spins at 1.26 rad/s; ours is traction-limited at about 2.6 rad/s (a known
  // gap, README): the check pins the direction and the order of magnitude
  CHECK(d.yaw_rate > 1.0);
  CHECK(d.yaw_rate < 3.0);
  CHECK(d.speed < 0.4);
}

TEST_CASE("Car: masses and sensors") {
  auto env = make_nav_env("Car", "Goal", 0);
  env->seed(2);
  std::vector<float> obs(env->spec().obs_dim);
  env->reset(obs.data());
  // spec §10: 0.030445 kg in all (chassis, two wheels, caster)
  CHECK(env->robot().body()->GetMass() == doctest::Approx(0.030445).epsilon(1e-3));
  // at rest: accelerometer (0, 0, 9.81), magnetometer of norm 0.5, caster matrix identity
  CHECK(obs[2] == doctest::Approx(9.81));
  CHECK(std::hypot(obs[9], obs[10]) == doctest::Approx(0.5));
  for (int i = 0; i < 9; ++i) CHECK(obs[15 + i] == doctest::Approx(i % 4 == 0 ? 1.0 : 0.0));
  // driving forward rolls the caster about body x: its joint velocity is non-zero and
  // its rotation matrix stays orthonormal
  const float a[2] = {1, 1};
  for (int i = 0; i < 50; ++i) env->step(a, obs.data());
  CHECK(std::abs(obs[12]) + std::abs(obs[13]) + std::abs(obs[14]) > 1.0);
  const float* R = obs.data() + 15;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += double(R[3 * i + k]) * R[3 * j + k];
      CHECK(dot == doctest::Approx(i == j ? 1.0 : 0.0).epsilon(1e-4));
    }
}

// Below saturation MuJoCo's explicit velocity servo overshoots every substep and its force clamp
// bounds the oscillation: the yaw rate sampled at control steps is not the servo's steady state
// 0.3·u/(0.09 + 0.005) = 3.16·u. The mean yaw rate over 1 s, measured by the real Safety-Gymnasium
// 1.0.0 (tests/oracle): u1 = 0.25: 0.642 rad/s, 0.5: 1.345; the explicit map
// w' = (w + h/I·0.3·clamp(u − 0.3·w, ±0.05))/(1 + h·0.005/I) (kv 1, gear 0.3) iterated by hand gives
// 0.643 and 1.350 (I = 2.649e-5 kg m² about the centre of mass).
TEST_CASE("Point: a half turn command turns at MuJoCo's 1.35 rad/s, not the servo's steady 1.58") {
  for (const auto& [u, want] : {std::pair{0.25f, 0.643}, std::pair{0.5f, 1.350}}) {
    auto env = make_nav_env("Point", "Goal", 0);
    env->seed(3);
    std::vector<float> obs(env->spec().obs_dim);
    env->reset(obs.data());
    env->place_agent(b2Vec2(0, 0), 0.3);
    const float a[2] = {0, u};
    double yaw0 = 0, prev = env->robot().yaw(), unwrapped = 0;
    for (int i = 0; i < 150; ++i) {
      env->step(a, obs.data());
      double d = env->robot().yaw() - prev;
      prev = env->robot().yaw();
      unwrapped += std::remainder(d, 2 * 3.14159265358979);
      if (i == 99) yaw0 = unwrapped;
    }
    const double rate = (unwrapped - yaw0) / (50 * 0.02);
    CAPTURE(u);
    CHECK(rate == doctest::Approx(want).epsilon(0.01));
  }
}

TEST_CASE("Point: mass, velocimeter and magnetometer in the body frame") {
  auto env = make_nav_env("Point", "Goal", 0);
  env->seed(3);
  std::vector<float> obs(env->spec().obs_dim);
  env->reset(obs.data());
  CHECK(env->robot().body()->GetMass() == doctest::Approx(5.18879e-3).epsilon(1e-4));
  env->place_agent(b2Vec2(0, 0), 0.5 * 3.14159265358979);  // facing world +y
  const float a[2] = {1, 0};
  for (int i = 0; i < 200; ++i) env->step(a, obs.data());
  // velocity along body +x only; magnetometer: field (0, -0.5, 0) seen facing +y = (-0.5, 0, 0).
  // With u1 = 0 the explicit yaw servo sits on an unstable fixed point: rounding starts the
  // clamp-bounded oscillation (gyro ±0.476 rad/s at control steps, as MuJoCo's at most headings)
  // but the heading stays put
  CHECK(obs[3] > 1.0);
  CHECK(std::abs(obs[4]) < 2e-2);
  CHECK(obs[9] == doctest::Approx(-0.5).epsilon(1e-2));
  CHECK(std::abs(obs[10]) < 2e-2);
  CHECK(std::abs(obs[8]) < 0.48);
  CHECK(std::abs(env->robot().yaw() - 0.5 * 3.14159265358979) < 0.01);
}
