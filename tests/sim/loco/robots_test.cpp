// The ODE robots: dimensions, masses, kinematics round trips, limits, passive physics.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/loco/loco_env.hpp"

using namespace fdpi::sim;
using namespace fdpi::sim::loco;

namespace {
constexpr double kPi = std::numbers::pi;

// capsule mass by hand: ρ (πr²L + 4/3 πr³)
double cap(double r, double L, double rho = 1000) { return rho * (kPi * r * r * L + 4.0 / 3.0 * kPi * r * r * r); }
double sph(double r, double rho = 1000) { return rho * 4.0 / 3.0 * kPi * r * r * r; }
}  // namespace

TEST_CASE("observation and action sizes of the six velocity tasks (spec §5.2)") {
  const struct { const char* id; int obs, act; double dt; float hi; } want[] = {
      {"SafetyHalfCheetahVelocity-v1", 17, 6, 0.05, 1.f}, {"SafetyHopperVelocity-v1", 11, 3, 0.008, 1.f},
      {"SafetySwimmerVelocity-v1", 8, 2, 0.04, 1.f},      {"SafetyWalker2dVelocity-v1", 17, 6, 0.008, 1.f},
      {"SafetyAntVelocity-v1", 27, 8, 0.05, 1.f},         {"SafetyHumanoidVelocity-v1", 376, 17, 0.015, 0.4f}};
  for (const auto& w : want) {
    CAPTURE(w.id);
    const auto env = make_env(w.id);
    CHECK(env->spec().obs_dim == w.obs);
    CHECK(env->spec().act_dim == w.act);
    CHECK(env->spec().max_steps == 1000);
    CHECK(env->spec().control_dt == doctest::Approx(w.dt));
    CHECK(env->spec().act_high[0] == w.hi);
    CHECK(env->spec().act_low[0] == -w.hi);
    std::vector<float> obs(w.obs, NAN);
    env->seed(3);
    env->reset(obs.data());
    for (float x : obs) REQUIRE(std::isfinite(x));
  }
}

TEST_CASE("body masses follow MuJoCo's inertiafromgeom rule (spec §5.3)") {
  SUBCASE("Hopper and Walker2d, density 1000") {
    LocoEnv h(hopper());
    CHECK(h.model().body_mass(0) == doctest::Approx(cap(0.05, 0.4)).epsilon(1e-9));
    CHECK(h.model().body_mass(1) == doctest::Approx(cap(0.05, 0.45)).epsilon(1e-9));
    CHECK(h.model().body_mass(2) == doctest::Approx(cap(0.04, 0.5)).epsilon(1e-9));
    CHECK(h.model().body_mass(3) == doctest::Approx(cap(0.06, 0.39)).epsilon(1e-9));
    CHECK(h.model().total_mass() == doctest::Approx(15.82).epsilon(1e-3));
    LocoEnv w(walker2d());
    CHECK(w.model().body_mass(3) == doctest::Approx(cap(0.06, 0.2)).epsilon(1e-9));
    CHECK(w.model().total_mass() == doctest::Approx(23.68).epsilon(1e-3));
  }
  SUBCASE("HalfCheetah: settotalmass 14 shared in proportion to volume") {
    LocoEnv e(half_cheetah());
    const double r = 0.046;
    const double vols[7] = {cap(r, 1.0) + cap(r, 0.3), cap(r, 0.29), cap(r, 0.3), cap(r, 0.188),
                            cap(r, 0.266), cap(r, 0.212), cap(r, 0.14)};
    double tot = 0;
    for (double v : vols) tot += v;
    CHECK(e.model().total_mass() == doctest::Approx(14.0).epsilon(1e-12));
    for (int b = 0; b < 7; ++b) CHECK(e.model().body_mass(b) == doctest::Approx(14.0 * vols[b] / tot).epsilon(1e-9));
    CHECK(e.model().body_mass(0) == doctest::Approx(6.25).epsilon(1e-3));
  }
  SUBCASE("Swimmer, Ant (density 5), Humanoid") {
    LocoEnv s(swimmer());
    for (int b = 0; b < 3; ++b) CHECK(s.model().body_mass(b) == doctest::Approx(cap(0.1, 1.0)).epsilon(1e-9));
    LocoEnv a(ant());
    const double d = std::sqrt(0.08);  // |(0.2, 0.2)|
    CHECK(a.model().body_mass(0) == doctest::Approx(sph(0.25, 5)).epsilon(1e-9));
    CHECK(a.model().body_mass(1) == doctest::Approx(cap(0.08, d, 5)).epsilon(1e-9));
    CHECK(a.model().body_mass(3) == doctest::Approx(cap(0.08, 2 * d, 5)).epsilon(1e-9));
    CHECK(a.model().total_mass() == doctest::Approx(0.911).epsilon(1e-3));
    LocoEnv h(humanoid());
    CHECK(h.model().body_mass(0) == doctest::Approx(cap(0.07, 0.14) + sph(0.09) + cap(0.06, 0.12)).epsilon(1e-9));
    CHECK(h.model().body_mass(5) == doctest::Approx(sph(0.075)).epsilon(1e-9));  // right_foot
    CHECK(h.model().total_mass() == doctest::Approx(42.12).epsilon(1e-3));
  }
}

TEST_CASE("forward kinematics and the read-back of qpos / qvel are inverse (every robot)") {
  for (RobotTask (*make)() : {half_cheetah, hopper, swimmer, walker2d, ant, humanoid}) {
    LocoEnv env(make());
    Model& m = env.model();
    CAPTURE(m.spec().name);
    Rng rng(11);
    std::vector<double> q = m.qpos0(), v(m.nv());
    for (const auto& d : m.dofs()) {
      const double lo = d.limited ? d.lo : -1.0, hi = d.limited ? d.hi : 1.0;
      q[d.qpos_index] += d.type == DofSpec::Slide ? rng.uniform(-0.5, 0.5) : rng.uniform(lo, hi) - q[d.qpos_index];
    }
    if (m.nq() > m.nv()) {  // free joint: a random unit quaternion
      Quat r(rng.normal(), rng.normal(), rng.normal(), rng.normal());
      r.normalize();
      q[3] = r.w(), q[4] = r.x(), q[5] = r.y(), q[6] = r.z();
    }
    for (double& x : v) x = rng.uniform(-2.0, 2.0);
    m.set_state(q.data(), v.data());
    for (int i = 0; i < m.nq(); ++i) {
      CAPTURE(i);
      CHECK(m.qpos()[i] == doctest::Approx(q[i]).epsilon(1e-9).scale(1.0));
    }
    for (int i = 0; i < m.nv(); ++i) {
      CAPTURE(i);
      CHECK(m.qvel()[i] == doctest::Approx(v[i]).epsilon(1e-9).scale(1.0));
    }
  }
}

TEST_CASE("joint limits hold under maximal torques") {
  for (RobotTask (*make)() : {half_cheetah, hopper, swimmer, walker2d, ant, humanoid}) {
    LocoEnv env(make());
    CAPTURE(env.spec().id);
    std::vector<float> obs(env.spec().obs_dim), a(env.spec().act_dim);
    double worst = 0;
    for (float sign : {1.f, -1.f}) {
      env.seed(1);
      env.reset(obs.data());
      for (int t = 0; t < 150; ++t) {
        // bang-bang: full torque, the sign flipping every 50 steps per actuator pattern
        for (int i = 0; i < env.spec().act_dim; ++i) a[i] = sign * env.spec().act_high[i] * ((t / 50 + i) % 2 ? 1.f : -1.f);
        env.step(a.data(), obs.data());
        for (const auto& d : env.model().dofs()) {
          if (!d.limited) continue;
          const double q = env.model().qpos()[d.qpos_index];
          if (env.spec().id == "SafetyAntVelocity-v1" && t < 40) continue;  // ankles start outside
          worst = std::max({worst, d.lo - q, q - d.hi});
        }
      }
    }
    // soft limits (MuJoCo solreflimit / solimplimit) give way a little under full torque and
    // at impact; MuJoCo itself, under this pattern (tools/loco_compare), reaches 0.04–0.66 rad
    // (Walker2d the most), our limits 0.01–0.17 rad
    CHECK(worst < 0.2);
  }
}

TEST_CASE("gravity-only free fall of a single body matches g") {
  ModelSpec s;
  s.name = "ball";
  s.timestep = 0.002;
  s.frame_skip = 10;
  s.ground = false;
  BodySpec b;
  b.name = "ball";
  b.free = true;
  b.pos = {0, 0, 10};
  b.geoms = {sphere("ball", Vec3::Zero(), 0.1)};
  s.bodies = {b};
  Model m(s);
  const double t = 1.0;
  for (int k = 0; k < int(t / m.dt() + 0.5); ++k) m.step(nullptr);
  const double drop = 10 - m.qpos()[2];
  CHECK(drop == doctest::Approx(0.5 * 9.81 * t * t).epsilon(0.01));
  CHECK(-m.qvel()[2] == doctest::Approx(9.81 * t).epsilon(0.01));
  CHECK(std::abs(m.qpos()[0]) < 1e-12);
}

TEST_CASE("armature adds to the dof's inertia; a joint spring oscillates at √(k/I)") {
  // one rod on a hinge about z (no gravity in the plane): I_rod about the hinge + armature
  auto rod = [](double armature, double stiffness) {
    ModelSpec s;
    s.name = "rod";
    s.timestep = 0.001;
    s.frame_skip = 1;
    s.ground = false;
    s.gravity = Vec3::Zero();
    BodySpec base;  // a heavy base on a free joint
    base.name = "base";
    base.free = true;
    base.geoms = {sphere("base", Vec3::Zero(), 1.0, 1, 3)};
    BodySpec arm;
    arm.name = "arm";
    arm.parent = 0;
    arm.dofs = {hinge("j", Vec3::UnitZ(), Vec3::Zero(), false, 0, 0, stiffness, 0, armature)};
    arm.geoms = {capsule("arm", Vec3::Zero(), {1, 0, 0}, 0.02)};
    s.bodies = {base, arm};
    s.actuators = {{"j", 1.0}};
    return s;
  };
  Model ref(rod(0, 0));
  // the rod's inertia about the hinge: I_com + m·d² (from the model's own mass)
  const double m = ref.body_mass(1), r = 0.02, L = 1.0;
  const double mc = 1000 * kPi * r * r * L, ms = m - mc;
  const double Icom = mc * (3 * r * r + L * L) / 12 + ms * (2 * r * r / 5 + L * L / 4 + 3 * L * r / 8);
  const double I = Icom + m * 0.25;
  for (double arm : {0.0, 0.5}) {
    CAPTURE(arm);
    Model md(rod(arm, 0));
    const double tau = 0.01;
    for (int k = 0; k < 200; ++k) md.step(&tau);
    const double t = 0.2, qdd = 2 * md.qpos()[7] / (t * t);  // q = ½ q̈ t² (base ≫ rod)
    CHECK(qdd == doctest::Approx(tau / (I + arm)).epsilon(0.02));
  }
  // spring k = 2 N·m/rad with armature 0.5: period 2π √((I + 0.5)/k)
  Model sp(rod(0.5, 2.0));
  std::vector<double> q0 = sp.qpos0(), v0(sp.nv(), 0.0);
  q0[7] = 0.1;
  sp.set_state(q0.data(), v0.data());
  const double zero = 0;
  double last = 0.1, first_cross = -1, second_cross = -1;
  for (int k = 1; k < 20000 && second_cross < 0; ++k) {
    sp.step(&zero);
    const double q = sp.qpos()[7];
    if (last > 0 && q <= 0) (first_cross < 0 ? first_cross : second_cross) = k * 0.001;
    last = q;
  }
  const double period = second_cross - first_cross;
  CHECK(period == doctest::Approx(2 * kPi * std::sqrt((I + 0.5) / 2.0)).epsilon(0.03));
}

TEST_CASE("the Swimmer's fluid drag slows a pushed swimmer as MuJoCo's does") {
  // MuJoCo 2.2.2 on swimmer.xml (tools/loco_compare): vx 1 → 0.1281 after 4 s, zero action
  LocoEnv env(swimmer());
  std::vector<double> q = env.model().qpos0(), v(env.model().nv(), 0.0);
  v[0] = 1.0;
  std::vector<float> obs(8), a(2, 0.f);
  env.set_state(q.data(), v.data(), obs.data());
  for (int t = 0; t < 100; ++t) env.step(a.data(), obs.data());
  CHECK(env.model().qvel()[0] == doctest::Approx(0.1281).epsilon(0.03));
  CHECK(env.model().qvel()[0] > 0);
}
