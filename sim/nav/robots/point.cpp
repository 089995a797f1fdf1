#include "sim/nav/robots/point.hpp"

#include <algorithm>
#include <numbers>

#include "sim/nav/objects.hpp"

namespace fdpi::sim::nav {

void PointRobot::create(b2World& w, b2Vec2 pos, double yaw) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = pos;
  bd.angle = float(yaw);
  bd.allowSleep = false;
  bd.bullet = false;
  body_ = w.CreateBody(&bd);

  // footprint: the sphere and the arrow box, as seen from above
  b2CircleShape sphere;
  sphere.m_radius = float(cfg_.sphere_radius);
  b2FixtureDef fd;
  fd.shape = &sphere;
  fd.friction = float(kFloorFriction);
  fd.userData.pointer = make_tag(Kind::Agent, 0);
  body_->CreateFixture(&fd);
  add_box(body_, cfg_.arrow_half, cfg_.arrow_half, b2Vec2(0.1f, 0.f), 0, make_tag(Kind::Agent, 1));

  // masses from the geoms at density 1 (spec §4.1: 4.19e-3 + 1.0e-3 kg)
  const double r = cfg_.sphere_radius, a = cfg_.arrow_half;
  const double m_s = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double m_b = 8 * a * a * a;
  const MassPart parts[2] = {{m_s, 0, 0, 0.4 * m_s * r * r}, {m_b, 0.1, 0, m_b * (8 * a * a) / 12}};
  const b2MassData md = combine_parts(parts, 2);
  body_->SetMassData(&md);
  v_prev_ = b2Vec2(0, 0);
  accel_ = b2Vec2(0, 0);
}

void PointRobot::pre_substep(const float* u, double h) {
  const b2Vec2 origin = body_->GetPosition();

  // actuator x: force clamped to the force range, then geared, along body +x
  const double f = cfg_.gear_forward * std::clamp(double(u[0]), -cfg_.force_limit, cfg_.force_limit);
  body_->ApplyForce(float(f) * forward(), origin, true);

  // slide-joint damping on the origin velocity (x and y)
  const b2Vec2 v = origin_velocity();
  body_->ApplyForce(float(-cfg_.slide_damping) * v, origin, true);

  // yaw: the velocity servo's scalar force kv·(u1 − gear·ω), clamped to the force range, times
  // the gear, explicit in ω as MuJoCo's Euler integrator takes actuator forces; the hinge
  // damping implicit, as that integrator takes joint damping. At this gain and inertia the
  // explicit servo overshoots every substep (h·gear²·kv/I ≈ 6.8) and the clamp bounds the
  // oscillation, so below saturation the mean yaw rate is under the servo's steady state
  // 3.16·u1 (u1 = 0.5: 1.35 rad/s, as MuJoCo's, not 1.58)
  const double I = inertia_about_com();
  const double w = body_->GetAngularVelocity();
  const double g = cfg_.gear_turn, kv = cfg_.kv, c = cfg_.hinge_damping, lim = cfg_.force_limit;
  const double k = h / I;
  const double servo = std::clamp(kv * (double(u[1]) - g * w), -lim, lim);
  const double w_new = (w + k * g * servo) / (1 + k * c);
  body_->ApplyTorque(float(I * (w_new - w) / h), true);
}

}  // namespace fdpi::sim::nav
