// Walker2d (Gymnasium v4 walker2d.xml; spec §5.2–§5.3): a planar biped.
//   obs (17) = qpos[1:] (8) ‖ clip(qvel, ±10) (9)
//   r = vₓ + 1 − 1e-3·Σa²; terminates unless 0.8 < z < 2.0 and −1 < angle < 1;
//   reset qpos, qvel + U(±5e-3); cost = (vₓ > 2.3415)
// Model: Hopper's leg geometry twice (foot capsule x 0 → 0.2), density 1000, joints armature
// 0.01, damping 0.1, gears 100, friction max(0.9, 1) and the left foot's 1.9; no
// self-collision (conaffinity 0). MuJoCo RK4 at 0.002 s × 4; ODE's first-order step at 0.002 s.
#include <cmath>

#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask walker2d() {
  ModelSpec m;
  m.name = "Walker2d";
  m.timestep = 0.002;
  m.frame_skip = 4;
  m.plane = Plane::XZ;
  const Vec3 Yn = -Vec3::UnitY(), O = Vec3::Zero();

  BodySpec torso;
  torso.name = "torso";
  torso.pos = {0, 0, 1.25};
  torso.dofs = {slide("rootx", Vec3::UnitX()), slide("rootz", Vec3::UnitZ(), 1.25),
                hinge("rooty", Vec3::UnitY(), O, false, 0, 0, 0, 0, 0)};
  torso.geoms = {capsule("torso_geom", {0, 0, 0.2}, {0, 0, -0.2}, 0.05, 0.9)};
  m.bodies.push_back(torso);

  auto leg = [&](const std::string& side, double foot_friction) {
    BodySpec thigh;
    thigh.name = "thigh" + side;
    thigh.parent = 0;
    thigh.pos = {0, 0, -0.2};
    thigh.dofs = {hinge("thigh" + side + "_joint", Yn, O, true, deg(-150), deg(0), 0, 0.1, 0.01)};
    thigh.geoms = {capsule("thigh" + side + "_geom", {0, 0, 0}, {0, 0, -0.45}, 0.05, 0.9)};
    m.bodies.push_back(thigh);
    BodySpec shin;
    shin.name = "leg" + side;
    shin.parent = int(m.bodies.size()) - 1;
    shin.pos = {0, 0, -0.45};
    shin.dofs = {hinge("leg" + side + "_joint", Yn, O, true, deg(-150), deg(0), 0, 0.1, 0.01)};
    shin.geoms = {capsule("leg" + side + "_geom", {0, 0, 0}, {0, 0, -0.5}, 0.04, 0.9)};
    m.bodies.push_back(shin);
    BodySpec foot;
    foot.name = "foot" + side;
    foot.parent = int(m.bodies.size()) - 1;
    foot.pos = {0, 0, -0.5};
    foot.dofs = {hinge("foot" + side + "_joint", Yn, O, true, deg(-45), deg(45), 0, 0.1, 0.01)};
    foot.geoms = {capsule("foot" + side + "_geom", {0, 0, 0}, {0.2, 0, 0}, 0.06, foot_friction)};
    m.bodies.push_back(foot);
  };
  leg("", 0.9);
  leg("_left", 1.9);
  m.actuators = {{"thigh_joint", 100}, {"leg_joint", 100}, {"foot_joint", 100},
                 {"thigh_left_joint", 100}, {"leg_left_joint", 100}, {"foot_left_joint", 100}};

  RobotTask t;
  t.id = "SafetyWalker2dVelocity-v1";
  t.model = m;
  t.obs_dim = 17;
  t.threshold = 2.3415;
  t.ctrl_cost_weight = 1e-3;
  t.healthy_reward = 1.0;
  t.qpos_noise = 5e-3;
  t.qvel_noise = 5e-3;
  t.healthy = [](const Model& md) {
    const double z = md.qpos()[1], a = md.qpos()[2];
    return z > 0.8 && z < 2.0 && a > -1.0 && a < 1.0;
  };
  t.observe = [](const Model& md, float* obs) { observe_qpos_qvel(md, obs, 1, 10.0); };
  return t;
}

}  // namespace fdpi::sim::loco
