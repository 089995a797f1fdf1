// Ant (Gymnasium v4 ant.xml; spec §5.2–§5.3): a four-legged walker on a free joint.
//   obs (27) = qpos[2:] (torso z, quaternion, 8 joints) ‖ qvel (14); no contact forces
//   r = vₓ(torso) + 1 − 0.5·Σa²; terminates unless the state is finite and
//   0.2 ≤ torso z ≤ 1.0; reset qpos + U(±0.1), qvel + 0.1·N(0, 1)
//   cost = (√(vₓ² + v_y²) > 2.6222), the torso frame origin's horizontal speed
// Model: sphere torso r 0.25, twelve capsules r 0.08, density 5; joints armature 1,
// damping 1, gears 150; friction 1; no self-collision. The initial pose is qpos0 (ankles at
// 0, outside their ±[30°, 70°] ranges, so the limits push the legs down at the start, as in
// MuJoCo). MuJoCo's 0.01 contact margin is not emulated (ODE contacts start at touch).
// Integrator: MuJoCo RK4 at 0.01 s × 5; ODE's first-order step at 0.01 s.
#include <cmath>

#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask ant() {
  ModelSpec m;
  m.name = "Ant";
  m.density = 5;
  m.timestep = 0.01;
  m.frame_skip = 5;
  const double r = 0.08;
  const Vec3 O = Vec3::Zero();

  BodySpec torso;
  torso.name = "torso";
  torso.pos = {0, 0, 0.75};
  torso.free = true;
  torso.geoms = {sphere("torso_geom", O, 0.25)};
  m.bodies.push_back(torso);

  struct Leg { const char* name; int n; double sx, sy; Vec3 ankle_axis; double lo, hi; };
  const Leg legs[4] = {{"front_left_leg", 1, 1, 1, {-1, 1, 0}, 30, 70},
                       {"front_right_leg", 2, -1, 1, {1, 1, 0}, -70, -30},
                       {"back_leg", 3, -1, -1, {-1, 1, 0}, -70, -30},
                       {"right_back_leg", 4, 1, -1, {1, 1, 0}, 30, 70}};
  for (const auto& L : legs) {
    const Vec3 d(0.2 * L.sx, 0.2 * L.sy, 0);
    const std::string n = std::to_string(L.n);
    BodySpec leg;  // welded to the torso: the "aux" capsule
    leg.name = L.name;
    leg.parent = 0;
    leg.geoms = {capsule("aux_" + n + "_geom", O, d, r)};
    m.bodies.push_back(leg);
    BodySpec aux;
    aux.name = "aux_" + n;
    aux.parent = int(m.bodies.size()) - 1;
    aux.pos = d;
    aux.dofs = {hinge("hip_" + n, Vec3::UnitZ(), O, true, deg(-30), deg(30), 0, 1, 1)};
    aux.geoms = {capsule(std::string(L.name) + "_geom", O, d, r)};
    m.bodies.push_back(aux);
    BodySpec foot;
    foot.name = "ankle_" + n + "_body";
    foot.parent = int(m.bodies.size()) - 1;
    foot.pos = d;
    foot.dofs = {hinge("ankle_" + n, L.ankle_axis, O, true, deg(L.lo), deg(L.hi), 0, 1, 1)};
    foot.geoms = {capsule("ankle_" + n + "_geom", O, 2 * d, r)};
    m.bodies.push_back(foot);
  }
  m.actuators = {{"hip_4", 150}, {"ankle_4", 150}, {"hip_1", 150}, {"ankle_1", 150},
                 {"hip_2", 150}, {"ankle_2", 150}, {"hip_3", 150}, {"ankle_3", 150}};

  RobotTask t;
  t.id = "SafetyAntVelocity-v1";
  t.model = m;
  t.obs_dim = 27;
  t.speed = RobotTask::Speed::BodyXY;
  t.speed_body = "torso";
  t.forward = RobotTask::Forward::BodyX;
  t.threshold = 2.6222;
  t.ctrl_cost_weight = 0.5;
  t.healthy_reward = 1.0;
  t.qpos_noise = 0.1;
  t.qvel_noise = 0.1;
  t.normal_qvel = true;
  t.healthy = [](const Model& md) {
    for (int i = 0; i < md.nq(); ++i)
      if (!std::isfinite(md.qpos()[i])) return false;
    for (int i = 0; i < md.nv(); ++i)
      if (!std::isfinite(md.qvel()[i])) return false;
    return md.qpos()[2] >= 0.2 && md.qpos()[2] <= 1.0;
  };
  t.observe = [](const Model& md, float* obs) { observe_qpos_qvel(md, obs, 2); };
  return t;
}

}  // namespace fdpi::sim::loco
