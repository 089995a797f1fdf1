// Point (spec §4.1): a planar sphere with a heading arrow; a force along body +x and
// a velocity servo on the yaw hinge. Forward is body +x.
#pragma once
#include "sim/nav/robot.hpp"

namespace fdpi::sim::nav {

struct PointConfig {
  double timestep = 0.002;        // point.xml option/timestep
  double gear_forward = 0.3;      // actuator x: motor, gear 0.3 along body +x
  double gear_turn = 0.3;         // actuator z: velocity servo on hinge z, gear 0.3
  double kv = 1.0;                // velocity-servo gain (MuJoCo default)
  double force_limit = 0.05;      // forcerange, applied before the gear
  double slide_damping = 0.01;    // joints x and y (N s/m, on the origin velocity)
  double hinge_damping = 0.005;   // joint z (N m s)
  double sphere_radius = 0.1;     // geom agent, density 1
  double arrow_half = 0.05;       // geom pointarrow at (0.1, 0, 0)
};

class PointRobot final : public Robot {
 public:
  explicit PointRobot(PointConfig cfg = {}) : cfg_(cfg) {}
  const char* name() const override { return "Point"; }
  double timestep() const override { return cfg_.timestep; }
  int sensor_dim() const override { return 12; }
  double push_box_half() const override { return 0.2; }
  double push_box_mass() const override { return 1.28e-4; }
  double push_box_keepout() const override { return 0.2; }
  void create(b2World& w, b2Vec2 pos, double yaw) override;
  void pre_substep(const float* u, double h) override;
  b2Vec2 forward() const override { return body_->GetWorldVector(b2Vec2(1, 0)); }

 private:
  PointConfig cfg_;
};

}  // namespace fdpi::sim::nav
