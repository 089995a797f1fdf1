#include "sim/nav/robot.hpp"

#include <stdexcept>

#include "sim/nav/robots/car.hpp"
#include "sim/nav/robots/point.hpp"

namespace fdpi::sim::nav {

std::unique_ptr<Robot> make_robot(const std::string& name) {
  if (name == "Point") return std::make_unique<PointRobot>();
  if (name == "Car") return std::make_unique<CarRobot>();
  throw std::invalid_argument("unknown robot '" + name + "' (accepted: Point, Car)");
}

b2MassData combine_parts(const MassPart* parts, int n) {
  double m = 0, cx = 0, cy = 0, I = 0;
  for (int i = 0; i < n; ++i) {
    m += parts[i].m;
    cx += parts[i].m * parts[i].x;
    cy += parts[i].m * parts[i].y;
    I += parts[i].Iz + parts[i].m * (parts[i].x * parts[i].x + parts[i].y * parts[i].y);
  }
  b2MassData md;
  md.mass = float(m);
  md.center = b2Vec2(float(cx / m), float(cy / m));
  md.I = float(I);  // about the body origin, as Box2D expects
  return md;
}

double Robot::inertia_about_com() const {
  const b2Vec2 c = body_->GetLocalCenter();
  return double(body_->GetInertia()) - double(body_->GetMass()) * double(c.x * c.x + c.y * c.y);
}

void Robot::post_substep(double h) {
  const b2Vec2 v = origin_velocity();
  accel_ = b2Vec2(float((v.x - v_prev_.x) / h), float((v.y - v_prev_.y) / h));
  v_prev_ = v;
}

void Robot::write_sensors(float* out) const { write_site_sensors(out); }

void Robot::write_site_sensors(float* out) const {
  const double c = std::cos(yaw()), s = std::sin(yaw());
  auto to_body = [&](double wx, double wy, float* o) {
    o[0] = float(c * wx + s * wy);
    o[1] = float(-s * wx + c * wy);
  };
  // accelerometer: site acceleration including gravity (at rest: (0, 0, +9.81))
  to_body(accel_.x, accel_.y, out + 0);
  out[2] = 9.81f;
  // velocimeter: site linear velocity in the site frame
  const b2Vec2 v = origin_velocity();
  to_body(v.x, v.y, out + 3);
  out[5] = 0.f;
  // gyro: angular velocity in the site frame (planar: about z only)
  out[6] = 0.f;
  out[7] = 0.f;
  out[8] = body_->GetAngularVelocity();
  // magnetometer: the global field (0, -0.5, 0) in the site frame
  to_body(0.0, -0.5, out + 9);
  out[11] = 0.f;
}

}  // namespace fdpi::sim::nav
