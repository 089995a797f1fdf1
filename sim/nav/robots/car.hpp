// Car (spec §4.2): a chassis with two driven rear wheels and a free ball caster at the
// front. Forward is body −y; body +x is the car's left.
//
// Top-down model: the chassis is one Box2D body carrying every geom's mass. The wheels
// and the caster ball keep their own spin states; their floor contacts (two edge points
// per wheel, one point under the ball) are solved each substep as Coulomb friction
// impulses with the static normal loads, coupled to the chassis and to the spins. This
// reproduces the MuJoCo car's traction limit (0.02 N m motors slip a 0.03 kg car) and the
// caster's rolling resistance (ball-joint damping, sliding once it exceeds μN).
#pragma once
#include "sim/nav/robot.hpp"

namespace fdpi::sim::nav {

struct CarConfig {
  double timestep = 0.004;      // car.xml option/timestep
  double torque_limit = 0.02;   // forcerange, gear 1
  double joint_damping = 0.001; // default joint damping (wheels, caster ball)
  double wheel_radius = 0.05;   // cylinder radius (geom default size)
  double wheel_width = 0.05;    // fromto length
  double ball_radius = 0.05;    // caster sphere
  double friction = 1.0;        // floor/wheel sliding friction
  int contact_iterations = 12;  // sequential-impulse passes per substep
};

class CarRobot final : public Robot {
 public:
  explicit CarRobot(CarConfig cfg = {}) : cfg_(cfg) {}
  const char* name() const override { return "Car"; }
  double timestep() const override { return cfg_.timestep; }
  int sensor_dim() const override { return 24; }
  double push_box_half() const override { return 0.125; }
  double push_box_mass() const override { return 1.5625e-5; }
  double push_box_keepout() const override { return 0.125; }
  void create(b2World& w, b2Vec2 pos, double yaw) override;
  void pre_substep(const float* u, double h) override;
  void post_substep(double h) override;
  void write_sensors(float* out) const override;
  b2Vec2 forward() const override { return body_->GetWorldVector(b2Vec2(0, -1)); }

  double wheel_speed(int i) const { return wheel_w_[i]; }  // rad/s, about body +x

 private:
  CarConfig cfg_;
  double wheel_I_ = 0, ball_I_ = 0, ball_m_ = 0;
  double wheel_w_[2] = {0, 0};           // left (x = −0.1), right (x = +0.1)
  double ball_w_[3] = {0, 0, 0};         // caster angular velocity relative to the chassis (chassis frame)
  double ball_q_[4] = {1, 0, 0, 0};      // caster orientation relative to the chassis (w, x, y, z)
  double n_wheel_ = 0, n_ball_ = 0;      // normal load per wheel contact point / under the ball (N)
};

}  // namespace fdpi::sim::nav
