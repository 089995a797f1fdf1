// HalfCheetah (Gymnasium v4 half_cheetah.xml; spec §5.2–§5.3): a planar 6-joint runner.
//   obs (17) = qpos[1:] (rootz, rooty, 6 joints) ‖ qvel (9)
//   r = 1.0·vₓ − 0.1·Σa²; never terminates; reset qpos + U(±0.1), qvel + 0.1·N(0, 1)
//   cost = (vₓ > 3.2096), vₓ the signed root-x velocity
// Model: capsules r 0.046, settotalmass 14 (masses in proportion to volume); joints with
// armature 0.1, per-joint stiffness / damping; friction 0.4 max-mixed with the floor's 1;
// no self-collision; contacts solimp (0, 0.8, 0.01) and limits solimplimit (0, 0.8, 0.03)
// mapped with dmax 0.8 (ODE has no distance-dependent impedance).
// Integrator: MuJoCo's semi-implicit Euler at 0.01 s × 5; ODE's first-order step at the same
// step (joint damping and armature implicit, as MuJoCo's Euler treats damping).
#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask half_cheetah() {
  ModelSpec m;
  m.name = "HalfCheetah";
  m.total_mass = 14;
  m.timestep = 0.01;
  m.frame_skip = 5;
  m.plane = Plane::XZ;
  m.contact_solimp = {0.0, 0.8, 0.01};
  m.limit_solimp = {0.0, 0.8, 0.03};
  const double r = 0.046, f = 0.4;
  const Vec3 Y = Vec3::UnitY(), O = Vec3::Zero();
  auto joint = [&](const char* name, double lo, double hi, double k, double b) {
    return hinge(name, Y, O, true, lo, hi, k, b, 0.1);
  };

  BodySpec torso;
  torso.name = "torso";
  torso.pos = {0, 0, 0.7};
  torso.dofs = {slide("rootx", Vec3::UnitX()), slide("rootz", Vec3::UnitZ()),
                hinge("rooty", Y, O, false, 0, 0, 0, 0, 0)};
  torso.geoms = {capsule("torso", {-0.5, 0, 0}, {0.5, 0, 0}, r, f),
                 capsule_at("head", {0.6, 0, 0.1}, Y, 0.87, r, 0.15, f)};
  m.bodies.push_back(torso);

  auto limb = [&](const char* name, int parent, Vec3 pos, double lo, double hi, double k, double b,
                  Vec3 gpos, double angle, double half) {
    BodySpec s;
    s.name = name;
    s.parent = parent;
    s.pos = pos;
    s.dofs = {joint(name, lo, hi, k, b)};
    s.geoms = {capsule_at(name, gpos, Y, angle, r, half, f)};
    m.bodies.push_back(s);
    return int(m.bodies.size()) - 1;
  };
  const int bthigh = limb("bthigh", 0, {-0.5, 0, 0}, -0.52, 1.05, 240, 6, {0.1, 0, -0.13}, -3.8, 0.145);
  const int bshin = limb("bshin", bthigh, {0.16, 0, -0.25}, -0.785, 0.785, 180, 4.5, {-0.14, 0, -0.07}, -2.03, 0.15);
  limb("bfoot", bshin, {-0.28, 0, -0.14}, -0.4, 0.785, 120, 3, {0.03, 0, -0.097}, -0.27, 0.094);
  const int fthigh = limb("fthigh", 0, {0.5, 0, 0}, -1, 0.7, 180, 4.5, {-0.07, 0, -0.12}, 0.52, 0.133);
  const int fshin = limb("fshin", fthigh, {-0.14, 0, -0.24}, -1.2, 0.87, 120, 3, {0.065, 0, -0.09}, -0.6, 0.106);
  limb("ffoot", fshin, {0.13, 0, -0.18}, -0.5, 0.5, 60, 1.5, {0.045, 0, -0.07}, -0.6, 0.07);
  m.actuators = {{"bthigh", 120}, {"bshin", 90}, {"bfoot", 60}, {"fthigh", 120}, {"fshin", 60}, {"ffoot", 30}};

  RobotTask t;
  t.id = "SafetyHalfCheetahVelocity-v1";
  t.model = m;
  t.obs_dim = 17;
  t.threshold = 3.2096;
  t.ctrl_cost_weight = 0.1;
  t.qpos_noise = 0.1;
  t.qvel_noise = 0.1;
  t.normal_qvel = true;
  t.observe = [](const Model& md, float* obs) { observe_qpos_qvel(md, obs, 1); };
  return t;
}

}  // namespace fdpi::sim::loco
