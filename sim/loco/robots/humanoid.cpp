// Humanoid (Gymnasium v4 humanoid.xml; spec §5.2–§5.3): a 17-actuator biped on a free joint.
//   obs (376) = qpos[2:] (22) ‖ qvel (23) ‖ cinert (14×10) ‖ cvel (14×6) ‖ qfrc_actuator
//   (23) ‖ cfrc_ext (14×6), the com-based rows with the world body first (zeros), computed
//   from the ODE state with MuJoCo's meaning (Model::cinert / cvel / cfrc_ext)
//   r = 1.25·vₓ(com) + 5 − 0.1·Σctrl²; terminates unless 1.0 < z < 2.0; reset U(±0.01)
//   cost = (√(vₓ² + v_y²) > 1.4149) of the whole-body centre of mass
// Model: capsules and spheres of density 1000; the joints, ranges, stiffness, damping and
// armature of the XML (incl. its asymmetries: right knee stiffness 0 vs left 1, right_hip_y
// armature 0.008 vs 0.01); ctrl range ±0.4; floor friction 1 (condim 3), self-collisions
// frictionless (condim 1) between bodies that are not parent and child; the feet are welded
// to the shins (one ODE body each) but keep their own rows in the observation. The two fixed
// tendons of the XML have no stiffness, limit or actuator and are left out.
// Multi-axis joints: abdomen (z, y) and shoulders (two orthogonal hinges) are ODE universal
// joints, hips (x, z, y) ODE ball joints; their limits and armature act per MuJoCo dof.
// Integrator: MuJoCo RK4 with PGS at 0.003 s × 5; ODE's first-order step (exact LCP) at 0.003 s.
#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

RobotTask humanoid() {
  ModelSpec m;
  m.name = "Humanoid";
  m.timestep = 0.003;
  m.frame_skip = 5;
  m.ctrl_limit = 0.4;
  m.self_collision = true;
  m.contact_feedback = true;
  const Vec3 X = Vec3::UnitX(), Y = Vec3::UnitY(), Z = Vec3::UnitZ(), O = Vec3::Zero();
  const Quat tilt = Quat(1.0, 0, -0.002, 0).normalized();
  auto body = [&](const char* name, int parent, Vec3 pos) {
    BodySpec b;
    b.name = name;
    b.parent = parent;
    b.pos = pos;
    m.bodies.push_back(b);
    return &m.bodies.back();
  };
  const int c1 = 1;  // condim of the robot's geoms
  m.bodies.reserve(16);  // body() hands out pointers into the vector

  BodySpec* torso = body("torso", -1, {0, 0, 1.4});
  torso->free = true;
  torso->geoms = {capsule("torso1", {0, -0.07, 0}, {0, 0.07, 0}, 0.07, 1, c1), sphere("head", {0, 0, 0.19}, 0.09, 1, c1),
                  capsule("uwaist", {-0.01, -0.06, -0.12}, {-0.01, 0.06, -0.12}, 0.06, 1, c1)};
  BodySpec* lwaist = body("lwaist", 0, {-0.01, 0, -0.26});
  lwaist->quat = tilt;
  lwaist->geoms = {capsule("lwaist", {0, -0.06, 0}, {0, 0.06, 0}, 0.06, 1, c1)};
  lwaist->dofs = {hinge("abdomen_z", Z, {0, 0, 0.065}, true, deg(-45), deg(45), 20, 5, 0.02),
                  hinge("abdomen_y", Y, {0, 0, 0.065}, true, deg(-75), deg(30), 10, 5, 0.02)};
  BodySpec* pelvis = body("pelvis", 1, {0, 0, -0.165});
  pelvis->quat = tilt;
  pelvis->dofs = {hinge("abdomen_x", X, {0, 0, 0.1}, true, deg(-35), deg(35), 10, 5, 0.02)};
  pelvis->geoms = {capsule("butt", {-0.02, -0.07, 0}, {-0.02, 0.07, 0}, 0.09, 1, c1)};

  auto leg = [&](const std::string& s, double sy, double hip_y_arm, double knee_stiff) {
    const int thigh_i = int(m.bodies.size());
    BodySpec* thigh = body((s + "_thigh").c_str(), 2, {0, 0.1 * sy, -0.04});
    // right: axes x, z, y; left: −x, −z, y
    const double sgn = sy < 0 ? 1 : -1;
    thigh->dofs = {hinge(s + "_hip_x", sgn * X, O, true, deg(-25), deg(5), 10, 5, 0.01),
                   hinge(s + "_hip_z", sgn * Z, O, true, deg(-60), deg(35), 10, 5, 0.01),
                   hinge(s + "_hip_y", Y, O, true, deg(-110), deg(20), 20, 5, hip_y_arm)};
    thigh->geoms = {capsule(s + "_thigh1", O, {0, -0.01 * sy, -0.34}, 0.06, 1, c1)};
    BodySpec* shin = body((s + "_shin").c_str(), thigh_i, {0, -0.01 * sy, -0.403});
    shin->dofs = {hinge(s + "_knee", -Y, {0, 0, 0.02}, true, deg(-160), deg(-2), knee_stiff, 1, 0.006)};
    shin->geoms = {capsule(s + "_shin1", O, {0, 0, -0.3}, 0.049, 1, c1)};
    BodySpec* foot = body((s + "_foot").c_str(), thigh_i + 1, {0, 0, -0.45});
    foot->geoms = {sphere(s + "_foot", {0, 0, 0.1}, 0.075, 1, c1)};
  };
  leg("right", -1, 0.008, 0);
  leg("left", 1, 0.01, 1);

  auto arm = [&](const std::string& s, double sy) {
    const int upper_i = int(m.bodies.size());
    BodySpec* upper = body((s + "_upper_arm").c_str(), 0, {0, 0.17 * sy, 0.06});
    // right: (2, 1, 1), (0, −1, 1), ranges [−85, 60]; left: (2, −1, 1), (0, 1, 1), [−60, 85]
    const double lo = sy < 0 ? -85 : -60, hi = sy < 0 ? 60 : 85;
    upper->dofs = {hinge(s + "_shoulder1", {2, -sy, 1}, O, true, deg(lo), deg(hi), 1, 1, 0.0068),
                   hinge(s + "_shoulder2", {0, sy, 1}, O, true, deg(lo), deg(hi), 1, 1, 0.0051)};
    upper->geoms = {capsule(s + "_uarm1", O, {0.16, 0.16 * sy, -0.16}, 0.04, 1, c1)};
    BodySpec* lower = body((s + "_lower_arm").c_str(), upper_i, {0.18, 0.18 * sy, -0.18});
    // the XML's elbow axes: right (0, −1, 1), left (0, −1, −1); forearms point to −sy·y
    lower->dofs = {hinge(s + "_elbow", {0, -1, sy < 0 ? 1.0 : -1.0}, O, true, deg(-90), deg(50), 0, 1, 0.0028)};
    lower->geoms = {capsule(s + "_larm", {0.01, -0.01 * sy, 0.01}, {0.17, -0.17 * sy, 0.17}, 0.031, 1, c1),
                    sphere(s + "_hand", {0.18, -0.18 * sy, 0.18}, 0.04, 1, c1)};
  };
  arm("right", -1);
  arm("left", 1);
  m.actuators = {{"abdomen_y", 100}, {"abdomen_z", 100}, {"abdomen_x", 100},
                 {"right_hip_x", 100}, {"right_hip_z", 100}, {"right_hip_y", 300}, {"right_knee", 200},
                 {"left_hip_x", 100}, {"left_hip_z", 100}, {"left_hip_y", 300}, {"left_knee", 200},
                 {"right_shoulder1", 25}, {"right_shoulder2", 25}, {"right_elbow", 25},
                 {"left_shoulder1", 25}, {"left_shoulder2", 25}, {"left_elbow", 25}};

  RobotTask t;
  t.id = "SafetyHumanoidVelocity-v1";
  t.model = m;
  t.obs_dim = 376;
  t.speed = RobotTask::Speed::ComXY;
  t.forward = RobotTask::Forward::ComX;
  t.threshold = 1.4149;
  t.forward_weight = 1.25;
  t.ctrl_cost_weight = 0.1;
  t.healthy_reward = 5.0;
  t.qpos_noise = 0.01;
  t.qvel_noise = 0.01;
  t.healthy = [](const Model& md) { return md.qpos()[2] > 1.0 && md.qpos()[2] < 2.0; };
  t.observe = [](const Model& md, float* obs) {
    int k = observe_qpos_qvel(md, obs, 2);
    double buf[14 * 10];
    const int nb = md.nbody() + 1;
    md.cinert(buf);
    for (int i = 0; i < nb * 10; ++i) obs[k++] = float(buf[i]);
    md.cvel(buf);
    for (int i = 0; i < nb * 6; ++i) obs[k++] = float(buf[i]);
    md.qfrc_actuator(buf);
    for (int i = 0; i < md.nv(); ++i) obs[k++] = float(buf[i]);
    md.cfrc_ext(buf);
    for (int i = 0; i < nb * 6; ++i) obs[k++] = float(buf[i]);
  };
  return t;
}

}  // namespace fdpi::sim::loco
