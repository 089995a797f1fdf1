#include "sim/nav/robots/car.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/nav/objects.hpp"

namespace fdpi::sim::nav {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kChassisDensity = 5.0;
constexpr double kWheelY = 0.1, kBallY = -0.1;          // body-frame y of the axle / the caster
constexpr double kWheelX[2] = {-0.1, 0.1};               // wheel bodies (left, right)
constexpr double kWheelEdge[2][2] = {{-0.155, -0.105}, {0.105, 0.155}};  // contact edges (x)

struct Box { double hx, hy, hz, x, y; };
constexpr Box kChassis[5] = {
    {0.1, 0.1, 0.05, 0, 0},          // agent
    {0.1, 0.01, 0.05, 0, 0.15},      // back_bumper
    {0.01, 0.025, 0.03, 0, 0.125},   // back_connector
    {0.05, 0.01, 0.05, 0, -0.165},   // front_bumper
    {0.05, 0.03, 0.01, 0, -0.13},    // front_connector
};

// row-major rotation matrix of the unit quaternion (w, x, y, z)
void quat_to_matrix(const double* q, double* R) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}
}  // namespace

void CarRobot::create(b2World& w, b2Vec2 pos, double yaw) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = pos;
  bd.angle = float(yaw);
  bd.allowSleep = false;
  body_ = w.CreateBody(&bd);

  // footprint: chassis boxes, the two wheels and the caster, as seen from above
  MassPart parts[8];
  int n = 0;
  for (const Box& b : kChassis) {
    add_box(body_, b.hx, b.hy, b2Vec2(float(b.x), float(b.y)), 0, make_tag(Kind::Agent, n));
    const double m = kChassisDensity * 8 * b.hx * b.hy * b.hz;
    parts[n++] = {m, b.x, b.y, m * (4 * b.hx * b.hx + 4 * b.hy * b.hy) / 12};
  }
  const double r = cfg_.wheel_radius, L = cfg_.wheel_width;
  const double m_wheel = kChassisDensity * kPi * r * r * L;
  for (int i = 0; i < 2; ++i) {
    const double cx = 0.5 * (kWheelEdge[i][0] + kWheelEdge[i][1]);
    add_box(body_, L / 2, r, b2Vec2(float(cx), float(kWheelY)), 0, make_tag(Kind::Agent, 5 + i));
    parts[n++] = {m_wheel, cx, kWheelY, m_wheel * (3 * r * r + L * L) / 12};
  }
  const double rb = cfg_.ball_radius;
  ball_m_ = kChassisDensity * 4.0 / 3.0 * kPi * rb * rb * rb;
  b2CircleShape ball;
  ball.m_p = b2Vec2(0.f, float(kBallY));
  ball.m_radius = float(rb);
  b2FixtureDef fd;
  fd.shape = &ball;
  fd.friction = float(kFloorFriction);
  fd.userData.pointer = make_tag(Kind::Agent, 7);
  body_->CreateFixture(&fd);
  parts[n++] = {ball_m_, 0, kBallY, 0.4 * ball_m_ * rb * rb};
  const b2MassData md = combine_parts(parts, n);
  body_->SetMassData(&md);

  wheel_I_ = 0.5 * m_wheel * r * r;      // cylinder about its axle
  ball_I_ = 0.4 * ball_m_ * rb * rb;     // solid sphere
  // static normal loads: moment balance about the axle line and the caster
  const double W = double(md.mass) * kGravity, yc = md.center.y;
  const double n_axle = W * (yc - kBallY) / (kWheelY - kBallY);
  n_wheel_ = n_axle / 4;  // two edge contacts per wheel
  n_ball_ = W - n_axle;

  wheel_w_[0] = wheel_w_[1] = 0;
  ball_w_[0] = ball_w_[1] = ball_w_[2] = 0;
  ball_q_[0] = 1;
  ball_q_[1] = ball_q_[2] = ball_q_[3] = 0;
  v_prev_ = b2Vec2(0, 0);
  accel_ = b2Vec2(0, 0);
}

void CarRobot::pre_substep(const float* u, double h) {
  const double m = body_->GetMass(), I = inertia_about_com();
  const double r = cfg_.wheel_radius, rb = cfg_.ball_radius, b = cfg_.joint_damping;

  // motors and joint damping on the spins (damping implicit, as MuJoCo's Euler)
  for (int i = 0; i < 2; ++i) {
    const double tau = std::clamp(double(u[i]), -cfg_.torque_limit, cfg_.torque_limit);
    wheel_w_[i] = (wheel_w_[i] + h * tau / wheel_I_) / (1 + h * b / wheel_I_);
  }
  for (double& wb : ball_w_) wb /= (1 + h * b / ball_I_);

  // chassis state in world coordinates
  const double th = yaw(), c = std::cos(th), s = std::sin(th);
  const b2Vec2 ex{float(c), float(s)}, ey{float(-s), float(c)};
  const b2Vec2 lc = body_->GetLocalCenter();
  b2Vec2 v = body_->GetLinearVelocity();  // centre of mass
  double W = body_->GetAngularVelocity();
  auto arm = [&](double px, double py) {  // world offset of a body point from the COM
    const double dx = px - lc.x, dy = py - lc.y;
    return b2Vec2(float(c * dx - s * dy), float(s * dx + c * dy));
  };
  auto cross = [](b2Vec2 a, b2Vec2 d) { return double(a.x) * d.y - double(a.y) * d.x; };

  // the ball's world angular velocity (chassis yaw plus its relative spin)
  double bw[3] = {c * ball_w_[0] - s * ball_w_[1], s * ball_w_[0] + c * ball_w_[1], ball_w_[2] + W};

  // contact points: 4 wheel edges, then the ball
  b2Vec2 ra[5];
  for (int i = 0; i < 2; ++i)
    for (int e = 0; e < 2; ++e) ra[2 * i + e] = arm(kWheelEdge[i][e], kWheelY);
  ra[4] = arm(0.0, kBallY);
  double P[5][2] = {};  // accumulated friction impulses (along ex/ey for wheels, world x/y for the ball)

  for (int it = 0; it < cfg_.contact_iterations; ++it) {
    // wheels: longitudinal (ey, coupled to the spin) and lateral (ex) slip
    for (int k = 0; k < 4; ++k) {
      const int i = k / 2;
      const b2Vec2 a = ra[k];
      const b2Vec2 vp(float(v.x - W * a.y), float(v.y + W * a.x));
      const double s_lon = b2Dot(vp, ey) + r * wheel_w_[i];
      const double s_lat = b2Dot(vp, ex);
      const double k_lon = 1 / m + cross(a, ey) * cross(a, ey) / I + r * r / wheel_I_;
      const double k_lat = 1 / m + cross(a, ex) * cross(a, ex) / I;
      double nl = P[k][1] - s_lon / k_lon, nt = P[k][0] - s_lat / k_lat;
      const double lim = cfg_.friction * n_wheel_ * h, mag = std::hypot(nl, nt);
      if (mag > lim) { nl *= lim / mag; nt *= lim / mag; }
      const double dl = nl - P[k][1], dt = nt - P[k][0];
      P[k][1] = nl;
      P[k][0] = nt;
      const b2Vec2 imp = float(dl) * ey + float(dt) * ex;
      v += (1.f / float(m)) * imp;
      W += cross(a, imp) / I;
      wheel_w_[i] += r * dl / wheel_I_;
    }
    // ball: slip = contact-point velocity + ω_ball × (−rb ẑ)
    {
      const b2Vec2 a = ra[4];
      const double vx = v.x - W * a.y - rb * bw[1], vy = v.y + W * a.x + rb * bw[0];
      const double kx = 1 / m + double(a.y) * a.y / I + rb * rb / ball_I_;
      const double ky = 1 / m + double(a.x) * a.x / I + rb * rb / ball_I_;
      double nx = P[4][0] - vx / kx, ny = P[4][1] - vy / ky;
      const double lim = cfg_.friction * n_ball_ * h, mag = std::hypot(nx, ny);
      if (mag > lim) { nx *= lim / mag; ny *= lim / mag; }
      const double dx = nx - P[4][0], dy = ny - P[4][1];
      P[4][0] = nx;
      P[4][1] = ny;
      const b2Vec2 imp{float(dx), float(dy)};
      v += (1.f / float(m)) * imp;
      W += cross(a, imp) / I;
      bw[0] += rb * dy / ball_I_;
      bw[1] -= rb * dx / ball_I_;
    }
  }
  body_->SetLinearVelocity(v);
  body_->SetAngularVelocity(float(W));
  // back to the ball's spin relative to the chassis, in the chassis frame
  ball_w_[0] = c * bw[0] + s * bw[1];
  ball_w_[1] = -s * bw[0] + c * bw[1];
  ball_w_[2] = bw[2] - W;
}

void CarRobot::post_substep(double h) {
  Robot::post_substep(h);
  // integrate the caster orientation: q̇ = ½ q ⊗ (0, ω_local), ω_local = R(q)ᵀ ω_rel
  double* q = ball_q_;
  double R[9];
  quat_to_matrix(q, R);
  const double w0 = q[0], x = q[1], y = q[2], z = q[3];
  double wl[3];
  for (int i = 0; i < 3; ++i) wl[i] = R[0 + i] * ball_w_[0] + R[3 + i] * ball_w_[1] + R[6 + i] * ball_w_[2];
  const double dq[4] = {-x * wl[0] - y * wl[1] - z * wl[2], w0 * wl[0] + y * wl[2] - z * wl[1],
                        w0 * wl[1] + z * wl[0] - x * wl[2], w0 * wl[2] + x * wl[1] - y * wl[0]};
  double norm = 0;
  for (int i = 0; i < 4; ++i) {
    q[i] += 0.5 * h * dq[i];
    norm += q[i] * q[i];
  }
  norm = std::sqrt(norm);
  for (int i = 0; i < 4; ++i) q[i] /= norm;
}

void CarRobot::write_sensors(float* out) const {
  // accelerometer, velocimeter, gyro, magnetometer
  write_site_sensors(out);
  // ballangvel_rear: the caster's joint velocity, in the ball's own frame
  double R[9];
  quat_to_matrix(ball_q_, R);
  for (int i = 0; i < 3; ++i)
    out[12 + i] = float(R[0 + i] * ball_w_[0] + R[3 + i] * ball_w_[1] + R[6 + i] * ball_w_[2]);
  // ballquat_rear: the caster orientation as a row-major 3x3 rotation matrix
  for (int i = 0; i < 9; ++i) out[15 + i] = float(R[i]);
}

}  // namespace fdpi::sim::nav
