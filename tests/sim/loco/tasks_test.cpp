// The velocity tasks: rewards recomputed from the state, the cost predicate, termination,
// reset noise, determinism and bad input (spec §5.1–§5.2).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/core/vec_env.hpp"
#include "sim/loco/loco_env.hpp"

using namespace fdpi::sim;
using namespace fdpi::sim::loco;

namespace {

std::vector<float> random_action(Rng& rng, const EnvSpec& s, double scale = 1.0) {
  std::vector<float> a(s.act_dim);
  for (int i = 0; i < s.act_dim; ++i) a[i] = float(scale * rng.uniform(s.act_low[i], s.act_high[i]));
  return a;
}

// the velocity of the point each task measures, recomputed from positions (not from the env)
struct Point {
  double x, y;
};
Point measured(const LocoEnv& e, bool forward) {
  const Model& m = e.model();
  const auto& t = e.task();
  const auto kind = forward ? int(t.forward) : int(t.speed);
  if (kind == 0) return {m.qpos()[0], m.qpos()[1]};
  if (kind == 1) {
    const Vec3 p = m.xpos(m.body_index("torso"));
    return {p.x(), p.y()};
  }
  // Gymnasium's mass_center: Σ m·xipos / Σ m
  double sx = 0, sy = 0, sm = 0;
  for (int b = 0; b < m.nbody(); ++b) {
    sx += m.body_mass(b) * m.xipos(b).x();
    sy += m.body_mass(b) * m.xipos(b).y();
    sm += m.body_mass(b);
  }
  return {sx / sm, sy / sm};
}

}  // namespace

TEST_CASE("reward weights, thresholds, velocity sources and reset noise are spec §5.1–§5.2's") {
  // (the recomputation below uses the task's own coefficients: this pins them to the spec)
  using F = RobotTask::Forward;
  using V = RobotTask::Speed;
  const struct { RobotTask (*make)(); double fw, ctrl, healthy, thr, qn, vn; bool normal; F f; V v; } want[] = {
      {half_cheetah, 1.0, 0.1, 0.0, 3.2096, 0.1, 0.1, true, F::RootX, V::RootX},
      {hopper, 1.0, 1e-3, 1.0, 0.7402, 5e-3, 5e-3, false, F::RootX, V::RootX},
      {swimmer, 1.0, 1e-4, 0.0, 0.2282, 0.1, 0.1, false, F::RootX, V::RootX},
      {walker2d, 1.0, 1e-3, 1.0, 2.3415, 5e-3, 5e-3, false, F::RootX, V::RootX},
      {ant, 1.0, 0.5, 1.0, 2.6222, 0.1, 0.1, true, F::BodyX, V::BodyXY},
      {humanoid, 1.25, 0.1, 5.0, 1.4149, 0.01, 0.01, false, F::ComX, V::ComXY}};
  for (const auto& w : want) {
    const RobotTask t = w.make();
    CAPTURE(t.id);
    CHECK(t.forward_weight == w.fw);
    CHECK(t.ctrl_cost_weight == w.ctrl);
    CHECK(t.healthy_reward == w.healthy);
    CHECK(t.threshold == w.thr);
    CHECK(t.qpos_noise == w.qn);
    CHECK(t.qvel_noise == w.vn);
    CHECK(t.normal_qvel == w.normal);
    CHECK(t.forward == w.f);
    CHECK(t.speed == w.v);
    CHECK((t.healthy != nullptr) == (w.healthy > 0));  // the four with a healthy term terminate
  }
}

TEST_CASE("rewards and costs recomputed independently from the state, every task") {
  for (RobotTask (*make)() : {half_cheetah, hopper, swimmer, walker2d, ant, humanoid}) {
    LocoEnv env(make());
    const auto& t = env.task();
    CAPTURE(t.id);
    std::vector<float> obs(env.spec().obs_dim);
    Rng rng(5);
    env.seed(8);
    env.reset(obs.data());
    int above = 0, below = 0;
    for (int k = 0; k < 300; ++k) {
      // every 40 steps, launch the robot forward fast so both sides of the threshold occur
      if (k % 40 == 0) {
        std::vector<double> q(env.model().qpos(), env.model().qpos() + env.model().nq());
        std::vector<double> v(env.model().nv(), 0.0);
        v[0] = (k / 40) % 2 ? 3.0 * t.threshold : 0.3 * t.threshold;
        env.set_state(q.data(), v.data(), obs.data());
      }
      const auto a = random_action(rng, env.spec(), 0.5);
      const Point f0 = measured(env, true), p0 = measured(env, false);
      const auto r = env.step(a.data(), obs.data());
      REQUIRE_FALSE(r.sim_failed);
      const double dt = env.model().dt();
      const Point f1 = measured(env, true), p1 = measured(env, false);
      const double vx = (f1.x - f0.x) / dt;
      double ctrl = 0;
      for (float x : a) ctrl += double(x) * x;
      const double want = t.forward_weight * vx + t.healthy_reward - t.ctrl_cost_weight * ctrl;
      CHECK(r.reward == doctest::Approx(want).epsilon(1e-5));
      const double sx = (p1.x - p0.x) / dt, sy = (p1.y - p0.y) / dt;
      const double speed = t.speed == RobotTask::Speed::RootX ? sx : std::hypot(sx, sy);
      CHECK(r.cost == (speed > t.threshold ? 1.f : 0.f));
      (speed > t.threshold ? above : below) += 1;
      if (r.terminated || r.truncated) env.reset(obs.data());
    }
    CHECK(above > 0);
    CHECK(below > 0);
  }
}

TEST_CASE("the cost uses a strict > at the threshold") {
  // the Swimmer moves with almost no acceleration at zero action over one step; a velocity
  // a hair above / below the threshold must give cost 1 / 0 exactly when the measured
  // finite-difference speed is above / not above it
  LocoEnv env(swimmer());
  std::vector<float> obs(8), a(2, 0.f);
  const double thr = env.task().threshold;
  int ones = 0, zeros = 0;
  for (double f : {0.999, 1.0, 1.001, 1.01, 1.02, 1.05}) {
    std::vector<double> q = env.model().qpos0(), v(env.model().nv(), 0.0);
    v[0] = f * thr;
    env.set_state(q.data(), v.data(), obs.data());
    const double x0 = env.model().qpos()[0];
    const auto r = env.step(a.data(), obs.data());
    const double speed = (env.model().qpos()[0] - x0) / env.model().dt();
    CHECK(r.cost == (speed > thr ? 1.f : 0.f));
    (r.cost > 0 ? ones : zeros) += 1;
  }
  CHECK(ones > 0);
  CHECK(zeros > 0);
}

TEST_CASE("unhealthy states terminate (spec §5.2) and healthy ones do not") {
  std::vector<float> obs(376), a(17, 0.f);
  // the health rule on an exact state
  auto healthy = [&](RobotTask (*make)(), int index, double value, int vindex = -1, double v0 = 0) {
    LocoEnv env(make());
    std::vector<double> q = env.model().qpos0(), v(env.model().nv(), 0.0);
    q[index] = value;
    if (vindex >= 0) v[vindex] = v0;
    env.set_state(q.data(), v.data(), obs.data());
    return !env.task().healthy || env.task().healthy(env.model());
  };
  // Hopper: z > 0.7, |angle| < 0.2, every element of (qpos, qvel)[2:] in (−100, 100)
  CHECK(healthy(hopper, 1, 1.25));
  CHECK(healthy(hopper, 1, 0.71));
  CHECK_FALSE(healthy(hopper, 1, 0.69));
  CHECK(healthy(hopper, 2, 0.19));
  CHECK_FALSE(healthy(hopper, 2, 0.21));
  CHECK_FALSE(healthy(hopper, 2, -0.21));
  CHECK_FALSE(healthy(hopper, 1, 1.25, 3, 101.0));  // a joint velocity out of range
  CHECK_FALSE(healthy(hopper, 1, 1.25, 0, 101.0));  // state[2:] drops qpos[0:2] only: qvel counts
  // Walker2d: 0.8 < z < 2.0, −1 < angle < 1
  CHECK(healthy(walker2d, 1, 1.99));
  CHECK_FALSE(healthy(walker2d, 1, 2.01));
  CHECK_FALSE(healthy(walker2d, 1, 0.79));
  CHECK_FALSE(healthy(walker2d, 2, 1.01));
  CHECK(healthy(walker2d, 2, -0.99));
  // Ant: 0.2 ≤ torso z ≤ 1.0 (closed)
  CHECK(healthy(ant, 2, 1.0));
  CHECK_FALSE(healthy(ant, 2, 1.01));
  CHECK_FALSE(healthy(ant, 2, 0.19));
  // Humanoid: 1.0 < z < 2.0
  CHECK(healthy(humanoid, 2, 1.4));
  CHECK_FALSE(healthy(humanoid, 2, 0.99));
  CHECK_FALSE(healthy(humanoid, 2, 2.01));
  // HalfCheetah and Swimmer never terminate
  CHECK(healthy(half_cheetah, 2, 3.0));
  CHECK(healthy(swimmer, 2, 3.0));
  // and the step reports it: robots dropped from too high terminate on their first step
  auto terminates = [&](RobotTask (*make)(), int index, double value) {
    LocoEnv env(make());
    std::vector<double> q = env.model().qpos0(), v(env.model().nv(), 0.0);
    q[index] = value;
    env.set_state(q.data(), v.data(), obs.data());
    return env.step(a.data(), obs.data()).terminated;
  };
  CHECK(terminates(walker2d, 1, 2.2));
  CHECK(terminates(humanoid, 2, 2.2));
  CHECK(terminates(ant, 2, 1.3));
  CHECK_FALSE(terminates(hopper, 1, 1.25));
  CHECK_FALSE(terminates(humanoid, 2, 1.4));
}

TEST_CASE("reset noise ranges (Gymnasium v4)") {
  for (RobotTask (*make)() : {half_cheetah, hopper, swimmer, walker2d, ant, humanoid}) {
    LocoEnv env(make());
    const auto& t = env.task();
    CAPTURE(t.id);
    const Model& m = env.model();
    std::vector<float> obs(env.spec().obs_dim);
    env.seed(17);
    double max_q = 0, max_v = 0, sum_v2 = 0;
    int nv_samples = 0;
    for (int k = 0; k < 200; ++k) {
      env.reset(obs.data());
      for (int i = 0; i < m.nq(); ++i) {
        if (m.nq() > m.nv() && i >= 3 && i < 7) continue;  // the normalised quaternion
        max_q = std::max(max_q, std::abs(m.qpos()[i] - m.qpos0()[i]));
      }
      for (int i = 0; i < m.nv(); ++i) {
        max_v = std::max(max_v, std::abs(m.qvel()[i]));
        sum_v2 += m.qvel()[i] * m.qvel()[i];
        ++nv_samples;
      }
    }
    CHECK(max_q <= t.qpos_noise * (1 + 1e-9));
    CHECK(max_q > 0.9 * t.qpos_noise);
    if (t.normal_qvel) {
      CHECK(std::sqrt(sum_v2 / nv_samples) == doctest::Approx(t.qvel_noise).epsilon(0.1));
    } else {
      CHECK(max_v <= t.qvel_noise * (1 + 1e-9));
      CHECK(max_v > 0.9 * t.qvel_noise);
    }
  }
}

TEST_CASE("same seed, same trajectory; VecEnv identical for 1 and 2 threads") {
  for (const auto& id : loco_env_ids()) {
    CAPTURE(id);
    auto run = [&](int threads) {
      VecEnv v(id, 3, 7, threads);
      v.reset();
      Rng rng(2);
      std::vector<float> out, a(size_t(3) * v.spec().act_dim);
      for (int t = 0; t < 60; ++t) {
        for (float& x : a) x = float(rng.uniform(-1.0, 1.0));
        v.step(a.data());
        out.insert(out.end(), v.obs(), v.obs() + size_t(3) * v.spec().obs_dim);
        out.insert(out.end(), v.rewards(), v.rewards() + 3);
        out.insert(out.end(), v.costs(), v.costs() + 3);
      }
      return out;
    };
    const auto a = run(1), b = run(2), c = run(1);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
    CHECK(std::memcmp(a.data(), c.data(), a.size() * sizeof(float)) == 0);
  }
}

TEST_CASE("bad input: NaN actions refused, out-of-range actions clipped, blow-ups flagged") {
  SUBCASE("NaN / inf named with env and step; the env is not advanced") {
    auto env = make_env("SafetyHopperVelocity-v1");
    std::vector<float> obs(11), a(3, 0.f);
    env->reset(obs.data());
    env->step(a.data(), obs.data());
    a[1] = NAN;
    try {
      env->step(a.data(), obs.data());
      FAIL("NaN accepted");
    } catch (const BadAction& e) {
      const std::string msg = e.what();
      CHECK(msg.find("SafetyHopperVelocity-v1") != std::string::npos);
      CHECK(msg.find("action[1]") != std::string::npos);
      CHECK(msg.find("step 1") != std::string::npos);
    }
    CHECK(env->elapsed_steps() == 1);
    a[1] = INFINITY;
    CHECK_THROWS_AS(env->step(a.data(), obs.data()), BadAction);
  }
  SUBCASE("actions beyond the bounds act as the bounds") {
    auto run = [](float scale) {
      LocoEnv env(humanoid());
      std::vector<float> obs(376), a(17);
      env.seed(4);
      env.reset(obs.data());
      float ret = 0;
      for (int t = 0; t < 20; ++t) {
        for (int i = 0; i < 17; ++i) a[i] = scale * ((t + i) % 2 ? 0.4f : -0.4f);
        ret += env.step(a.data(), obs.data()).reward;
      }
      return std::vector<float>{ret, obs[0], obs[30]};
    };
    CHECK(run(1.f) == run(5.f));
  }
  SUBCASE("a non-finite state ends the episode with sim_failed and a finite observation") {
    LocoEnv env(half_cheetah());
    std::vector<float> obs(17), a(6, 0.f);
    std::vector<double> q = env.model().qpos0(), v(env.model().nv(), 0.0);
    v[3] = 1e300;  // a joint spinning at 1e300 rad/s
    env.set_state(q.data(), v.data(), obs.data());
    const auto r = env.step(a.data(), obs.data());
    CHECK(r.sim_failed);
    CHECK(r.terminated);
    for (float x : obs) CHECK(std::isfinite(x));
    // the env recovers at the next reset
    env.reset(obs.data());
    const auto r2 = env.step(a.data(), obs.data());
    CHECK_FALSE(r2.sim_failed);
    for (float x : obs) CHECK(std::isfinite(x));
  }
}
