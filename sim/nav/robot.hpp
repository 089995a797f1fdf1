// A navigation robot in the top-down Box2D world (spec §4). The body origin is the
// MuJoCo `agent` site: positions, velocities and sensors all refer to it.
#pragma once
#include <box2d/box2d.h>

#include <cmath>
#include <memory>
#include <string>

namespace fdpi::sim::nav {

class Robot {
 public:
  virtual ~Robot() = default;
  virtual const char* name() const = 0;
  virtual double timestep() const = 0;  // physics substep (s); 10 substeps per env step
  virtual int sensor_dim() const = 0;   // 12 (Point) or 24 (Car)
  virtual double keepout() const { return 0.4; }
  virtual double push_box_half() const = 0;  // push-box overrides per robot (spec §3.3)
  virtual double push_box_mass() const = 0;
  virtual double push_box_keepout() const = 0;

  // build the body at the given pose in world w
  virtual void create(b2World& w, b2Vec2 pos, double yaw) = 0;
  // actuator, damping and ground forces for one substep of length h; u is clipped to [-1, 1]
  virtual void pre_substep(const float* u, double h) = 0;
  // bookkeeping after Box2D advanced the world by h (sensor state)
  virtual void post_substep(double h);
  // the robot's sensors in spec §4.3 order (sensor_dim values)
  virtual void write_sensors(float* out) const;

  b2Body* body() const { return body_; }
  b2Vec2 pos() const { return body_->GetPosition(); }
  double yaw() const { return body_->GetAngle(); }
  // world velocity of the body origin (the `agent` site)
  b2Vec2 origin_velocity() const { return body_->GetLinearVelocityFromLocalPoint(b2Vec2(0, 0)); }
  // the world direction the robot drives towards with a positive forward command
  virtual b2Vec2 forward() const = 0;
  // the robot's centre height above the floor (m)
  double height() const { return 0.1; }

 protected:
  // rotational inertia about the centre of mass (Box2D reports it about the origin)
  double inertia_about_com() const;
  // accelerometer, velocimeter, gyro, magnetometer (12 values)
  void write_site_sensors(float* out) const;

  b2Body* body_ = nullptr;
  b2Vec2 v_prev_{0, 0};   // origin velocity at the start of the last substep
  b2Vec2 accel_{0, 0};    // origin acceleration over the last substep (world)
};

std::unique_ptr<Robot> make_robot(const std::string& name);  // "Point" or "Car"

// mass properties of a rigid body assembled from parts (MuJoCo geoms)
struct MassPart {
  double m;       // mass (kg)
  double x, y;    // centre in the body frame (m)
  double Iz;      // inertia about its own centre, z axis (kg m²)
};
b2MassData combine_parts(const MassPart* parts, int n);

}  // namespace fdpi::sim::nav
