// Hopper (Gymnasium v4 hopper.xml; spec §5.2–§5.3): a planar one-legged hopper.
//   obs (11) = qpos[1:] (5) ‖ clip(qvel, ±10) (6)
//   r = vₓ + 1 − 1e-3·Σa²; terminates unless z > 0.7, |angle| < 0.2 and every element of
//   (qpos, qvel)[2:] lies in (−100, 100); reset qpos, qvel + U(±5e-3)
//   cost = (vₓ > 0.7402)
// Model (global coordinates in the XML, written here relative to each body's joint): density
// 1000, joints armature 1, damping 1; geoms condim 1 against the floor's 3 (→ 3), friction
// max(0.9 | 2.0, 1); contacts solimp dmax 0.8; self-collision between non-adjacent bodies.
// Integrator: MuJoCo RK4 at 0.002 s × 4; ODE's first-order step at the same 0.002 s (the
// step is small against the fastest joint mode, so the integration error stays small).
#include <cmath>

#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask hopper() {
  ModelSpec m;
  m.name = "Hopper";
  m.timestep = 0.002;
  m.frame_skip = 4;
  m.plane = Plane::XZ;
  m.contact_solimp = {0.8, 0.8, 0.01};
  m.self_collision = true;
  const Vec3 Yn = -Vec3::UnitY(), O = Vec3::Zero();

  BodySpec torso;
  torso.name = "torso";
  torso.pos = {0, 0, 1.25};
  torso.dofs = {slide("rootx", Vec3::UnitX()), slide("rootz", Vec3::UnitZ(), 1.25),
                hinge("rooty", Vec3::UnitY(), O, false, 0, 0, 0, 0, 0)};
  torso.geoms = {capsule("torso_geom", {0, 0, 0.2}, {0, 0, -0.2}, 0.05, 0.9, 1)};
  m.bodies.push_back(torso);

  BodySpec thigh;  // joint at world z 1.05
  thigh.name = "thigh";
  thigh.parent = 0;
  thigh.pos = {0, 0, -0.2};
  thigh.dofs = {hinge("thigh_joint", Yn, O, true, deg(-150), deg(0), 0, 1, 1)};
  thigh.geoms = {capsule("thigh_geom", {0, 0, 0}, {0, 0, -0.45}, 0.05, 0.9, 1)};
  m.bodies.push_back(thigh);

  BodySpec leg;  // joint at world z 0.6
  leg.name = "leg";
  leg.parent = 1;
  leg.pos = {0, 0, -0.45};
  leg.dofs = {hinge("leg_joint", Yn, O, true, deg(-150), deg(0), 0, 1, 1)};
  leg.geoms = {capsule("leg_geom", {0, 0, 0}, {0, 0, -0.5}, 0.04, 0.9, 1)};
  m.bodies.push_back(leg);

  BodySpec foot;  // joint at world z 0.1
  foot.name = "foot";
  foot.parent = 2;
  foot.pos = {0, 0, -0.5};
  foot.dofs = {hinge("foot_joint", Yn, O, true, deg(-45), deg(45), 0, 1, 1)};
  foot.geoms = {capsule("foot_geom", {-0.13, 0, 0}, {0.26, 0, 0}, 0.06, 2.0, 1)};
  m.bodies.push_back(foot);
  m.actuators = {{"thigh_joint", 200}, {"leg_joint", 200}, {"foot_joint", 200}};

  RobotTask t;
  t.id = "SafetyHopperVelocity-v1";
  t.model = m;
  t.obs_dim = 11;
  t.threshold = 0.7402;
  t.ctrl_cost_weight = 1e-3;
  t.healthy_reward = 1.0;
  t.qpos_noise = 5e-3;
  t.qvel_noise = 5e-3;
  t.healthy = [](const Model& md) {
    const double* q = md.qpos();
    for (int i = 2; i < md.nq(); ++i)
      if (!(q[i] > -100 && q[i] < 100)) return false;
    for (int i = 0; i < md.nv(); ++i)
      if (!(md.qvel()[i] > -100 && md.qvel()[i] < 100)) return false;
    return q[1] > 0.7 && q[2] > -0.2 && q[2] < 0.2;
  };
  t.observe = [](const Model& md, float* obs) { observe_qpos_qvel(md, obs, 1, 10.0); };
  return t;
}

}  // namespace fdpi::sim::loco
