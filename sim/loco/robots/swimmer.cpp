// Swimmer (Gymnasium v4 swimmer.xml; spec §5.2–§5.4): three links swimming in a viscous
// medium in the x–y plane.
//   obs (8) = qpos[2:] (free_body_rot, motor1_rot, motor2_rot) ‖ qvel (5)
//   r = vₓ − 1e-4·Σa²; never terminates; reset qpos, qvel + U(±0.1); cost = (vₓ > 0.2282)
// Model: capsules r 0.1, length 1, density 1000; hinge armature 0.1, range ±100°, gears 150;
// no contacts (collision="predefined" with no pairs). The medium (density 4000, viscosity
// 0.1) drives MuJoCo's inertia-box fluid model, implemented in Model::apply_fluid.
// Left out: the 0.1 armature MuJoCo also gives the three root dofs (0.1 kg against 106.8 kg,
// 0.1 kg·m² against the body's ≈ 40 kg·m² yaw inertia).
// Integrator: MuJoCo RK4 at 0.01 s × 4; ODE's first-order step at 0.01 s (the dynamics are
// slow and overdamped).
#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask swimmer() {
  ModelSpec m;
  m.name = "Swimmer";
  m.timestep = 0.01;
  m.frame_skip = 4;
  m.plane = Plane::XY;
  m.ground = false;
  m.fluid_density = 4000;
  m.fluid_viscosity = 0.1;
  const Vec3 Z = Vec3::UnitZ(), O = Vec3::Zero();

  BodySpec torso;
  torso.name = "torso";
  torso.dofs = {slide("slider1", Vec3::UnitX()), slide("slider2", Vec3::UnitY()),
                hinge("free_body_rot", Z, O, false, 0, 0, 0, 0, 0)};
  torso.geoms = {capsule("torso", {1.5, 0, 0}, {0.5, 0, 0}, 0.1)};
  m.bodies.push_back(torso);
  BodySpec mid;
  mid.name = "mid";
  mid.parent = 0;
  mid.pos = {0.5, 0, 0};
  mid.dofs = {hinge("motor1_rot", Z, O, true, deg(-100), deg(100), 0, 0, 0.1)};
  mid.geoms = {capsule("mid", {0, 0, 0}, {-1, 0, 0}, 0.1)};
  m.bodies.push_back(mid);
  BodySpec back;
  back.name = "back";
  back.parent = 1;
  back.pos = {-1, 0, 0};
  back.dofs = {hinge("motor2_rot", Z, O, true, deg(-100), deg(100), 0, 0, 0.1)};
  back.geoms = {capsule("back", {0, 0, 0}, {-1, 0, 0}, 0.1)};
  m.bodies.push_back(back);
  m.actuators = {{"motor1_rot", 150}, {"motor2_rot", 150}};

  RobotTask t;
  t.id = "SafetySwimmerVelocity-v1";
  t.model = m;
  t.obs_dim = 8;
  t.threshold = 0.2282;
  t.ctrl_cost_weight = 1e-4;
  t.qpos_noise = 0.1;
  t.qvel_noise = 0.1;
  t.observe = [](const Model& md, float* obs) { observe_qpos_qvel(md, obs, 2); };
  return t;
}

}  // namespace fdpi::sim::loco
