// What one velocity-constrained locomotion robot defines (one file per robot in robots/):
// its MuJoCo-style model, the Gymnasium v4 observation, reward terms, health rule and reset
// noise, and the Safety-Gymnasium v1 velocity constraint (spec §5).
#pragma once
#include <functional>
#include <numbers>
#include <string>

#include "sim/loco/model.hpp"

namespace fdpi::sim::loco {

struct RobotTask {
  std::string id;          // e.g. "SafetyHalfCheetahVelocity-v1"
  ModelSpec model;
  int obs_dim = 0;
  // velocity constraint: cost = (v > threshold), strict (spec §5.1)
  enum class Speed { RootX, BodyXY, ComXY } speed = Speed::RootX;
  std::string speed_body;   // BodyXY: the body whose frame origin is tracked (Ant: torso)
  double threshold = 0;
  // reward = forward_weight·vₓ + healthy_reward − ctrl_cost_weight·Σa² (spec §5.2)
  enum class Forward { RootX, BodyX, ComX } forward = Forward::RootX;
  double forward_weight = 1.0;
  double ctrl_cost_weight = 0.0;
  double healthy_reward = 0.0;
  // reset: qpos0 + U(±qpos_noise); qvel + qvel_noise·N(0, 1) if normal_qvel else U(±qvel_noise)
  double qpos_noise = 0, qvel_noise = 0;
  bool normal_qvel = false;
  // termination (null: never terminates)
  std::function<bool(const Model&)> healthy;
  // the observation (obs_dim floats) from the model's current state
  std::function<void(const Model&, float*)> observe;
};

RobotTask half_cheetah();
RobotTask hopper();
RobotTask swimmer();
RobotTask walker2d();
RobotTask ant();
RobotTask humanoid();

// Gymnasium's qpos[first:] ‖ qvel observation, qvel clipped to ±clip when clip > 0
// (HalfCheetah first = 1; Hopper, Walker2d first = 1, clip 10; Swimmer, Ant first = 2)
inline int observe_qpos_qvel(const Model& md, float* obs, int first, double clip = 0) {
  int k = 0;
  for (int i = first; i < md.nq(); ++i) obs[k++] = float(md.qpos()[i]);
  for (int i = 0; i < md.nv(); ++i) {
    const double v = md.qvel()[i];
    obs[k++] = float(clip > 0 ? (v < -clip ? -clip : (v > clip ? clip : v)) : v);
  }
  return k;
}

// small builders shared by the robot files
inline double deg(double d) { return d * std::numbers::pi / 180.0; }

inline GeomSpec capsule(std::string name, Vec3 a, Vec3 b, double r, double friction = 1.0, int condim = 3) {
  GeomSpec g;
  g.type = GeomSpec::Capsule;
  g.name = std::move(name);
  g.a = a;
  g.b = b;
  g.radius = r;
  g.friction = friction;
  g.condim = condim;
  return g;
}

// MuJoCo's pos + axisangle + half-length capsule (axis along the rotated z)
inline GeomSpec capsule_at(std::string name, Vec3 pos, Vec3 rot_axis, double angle, double r, double half,
                           double friction = 1.0, int condim = 3) {
  const Vec3 d = Eigen::AngleAxisd(angle, rot_axis.normalized()) * Vec3::UnitZ();
  return capsule(std::move(name), pos - half * d, pos + half * d, r, friction, condim);
}

inline GeomSpec sphere(std::string name, Vec3 c, double r, double friction = 1.0, int condim = 3) {
  GeomSpec g;
  g.type = GeomSpec::Sphere;
  g.name = std::move(name);
  g.a = c;
  g.radius = r;
  g.friction = friction;
  g.condim = condim;
  return g;
}

inline DofSpec hinge(std::string name, Vec3 axis, Vec3 anchor, bool limited, double lo, double hi,
                     double stiffness, double damping, double armature) {
  DofSpec d;
  d.type = DofSpec::Hinge;
  d.name = std::move(name);
  d.axis = axis;
  d.anchor = anchor;
  d.limited = limited;
  d.lo = lo;
  d.hi = hi;
  d.stiffness = stiffness;
  d.damping = damping;
  d.armature = armature;
  return d;
}

inline DofSpec slide(std::string name, Vec3 axis, double ref = 0) {
  DofSpec d;
  d.type = DofSpec::Slide;
  d.name = std::move(name);
  d.axis = axis;
  d.ref = ref;
  return d;
}

}  // namespace fdpi::sim::loco
