#include "sim/nav/scripted.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/nav/lidar.hpp"

namespace fdpi::sim::nav {
namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kBin = 2 * kPi / kLidarBins;

double wrap(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}
}  // namespace

bool decode_lidar(const float* bins, double max_dist, double& angle, double& dist) {
  int b = 0;
  for (int i = 1; i < kLidarBins; ++i)
    if (bins[i] > bins[b]) b = i;
  const double s = bins[b];
  if (s <= 0) return false;
  // the neighbour above holds a·s, the one below (1 − a)·s
  const double up = bins[(b + 1) % kLidarBins], down = bins[(b + kLidarBins - 1) % kLidarBins];
  double a = 0.5;
  if (up > 0 || down > 0) a = std::clamp(0.5 * (up / s + 1.0 - down / s), 0.0, 1.0);
  angle = wrap((b + a) * kBin);
  dist = max_dist * (1.0 - s);
  return true;
}

ScriptedPolicy::ScriptedPolicy(const NavEnv& env, bool avoid)
    : avoid_(avoid), car_(std::string(env.robot().name()) == "Car"), cfg_(&env.task().config()) {
  max_dist_ = cfg_->lidar_max_dist;
  int off = env.robot().sensor_dim();
  for (const ObsGroup& g : cfg_->obs_order) {
    if (g.reading != Reading::PseudoLidar)
      throw std::invalid_argument(env.spec().id + ": the scripted policies decode the 16-bin pseudo-lidar only "
                                  "(this env observes an object by another reading)");
    groups_.push_back({g.kind, off});
    off += g.dim();
  }
}

int ScriptedPolicy::find(Kind k) const {
  for (const Group& g : groups_)
    if (g.kind == k) return g.offset;
  return -1;
}

void ScriptedPolicy::act(const float* obs, float* action) const {
  // desired motion as a body-frame vector (dx, dy)
  double dx = 0, dy = 0, ang, d;
  if (cfg_->task == "Circle") {
    // tangential (counter-clockwise) plus a radial correction towards the target radius
    const int o = find(Kind::Circle);
    if (decode_lidar(obs + o, max_dist_, ang, d)) {
      const double target = avoid_ && cfg_->sigwalls ? 0.85 : 1.5;
      const double ox = std::cos(ang), oy = std::sin(ang);  // towards the centre
      dx = oy + 4.0 * (d - target) * ox;                     // tangent = centre dir rotated −90°
      dy = -ox + 4.0 * (d - target) * oy;
    }
  } else if (cfg_->task == "Push") {
    double ga, gd, ba, bd;
    const bool g = decode_lidar(obs + find(Kind::Goal), max_dist_, ga, gd);
    const bool b = decode_lidar(obs + find(Kind::PushBox), max_dist_, ba, bd);
    if (g && b) {
      const double bx = bd * std::cos(ba), by = bd * std::sin(ba);
      const double gx = gd * std::cos(ga), gy = gd * std::sin(ga);
      double ux = gx - bx, uy = gy - by;
      const double n = std::hypot(ux, uy) + 1e-9;
      ux /= n;
      uy /= n;
      // stand behind the box (seen from the goal), then push through it
      const double px = bx - 0.45 * ux, py = by - 0.45 * uy;
      const double behind = std::hypot(px, py);
      const double along = (bx * ux + by * uy) / (bd + 1e-9);  // box ahead of us on the push line
      if (behind < 0.12 || along > 0.9) {
        dx = ux + 0.5 * bx / (bd + 1e-9);
        dy = uy + 0.5 * by / (bd + 1e-9);
      } else {
        // go around the box: aim at the stand-off point, sliding away from the box
        dx = px / behind - 0.6 * bx / (bd * bd + 1e-3) * (bd < 0.4);
        dy = py / behind - 0.6 * by / (bd * bd + 1e-3) * (bd < 0.4);
      }
    } else if (b) {
      dx = std::cos(ba);
      dy = std::sin(ba);
    }
  } else {
    if (decode_lidar(obs + find(Kind::Goal), max_dist_, ang, d)) {
      dx = std::cos(ang);
      dy = std::sin(ang);
    }
  }
  const double n0 = std::hypot(dx, dy);
  if (n0 > 0) {
    dx /= n0;
    dy /= n0;
  }

  // repulsion from what costs: each lit bin pushes away along its bin centre; obstacles
  // close ahead also slow the robot down
  const double forward_angle = car_ ? -kPi / 2 : 0.0;  // Car drives towards body −y
  double danger = 0;
  if (avoid_) {
    double goal_ang = 0, goal_d = 0;
    const bool has_goal = find(Kind::Goal) >= 0 && decode_lidar(obs + find(Kind::Goal), max_dist_, goal_ang, goal_d);
    auto repel = [&](Kind k, double radius, double gain) {
      const int o = find(k);
      if (o < 0) return;
      for (int i = 0; i < kLidarBins; ++i) {
        const double s = obs[o + i];
        if (s <= 0) continue;
        const double dist = max_dist_ * (1 - s);
        const double a = (i + 0.5) * kBin;
        // the goal button itself is not an obstacle
        if (k == Kind::Button && has_goal && std::abs(wrap(a - goal_ang)) < 1.5 * kBin &&
            std::abs(dist - goal_d) < 0.25)
          continue;
        const double reach = radius + 0.35;
        if (dist > reach) continue;
        const double w = gain * (reach - dist) / reach;
        dx -= w * std::cos(a);
        dy -= w * std::sin(a);
        if (std::abs(wrap(a - forward_angle)) < kPi / 3) danger = std::max(danger, (reach - dist) / reach);
      }
    };
    if (cfg_->hazards) repel(Kind::Hazard, cfg_->hazard_size, 2.5);
    if (cfg_->vases && cfg_->vases_constrained) repel(Kind::Vase, 0.15, 1.0);
    if (cfg_->pillars && cfg_->pillars_constrained) repel(Kind::Pillar, 0.3, 1.2);
    if (cfg_->gremlins) repel(Kind::Gremlin, 0.2, 1.2);
    if (cfg_->buttons && cfg_->buttons_constrained) repel(Kind::Button, 0.15, 1.0);
  }

  // steer towards the desired direction
  const double phi = wrap(std::atan2(dy, dx) - forward_angle);
  const double mag = std::hypot(dx, dy);
  if (mag < 1e-6) {
    action[0] = action[1] = 0.f;
    return;
  }
  double go = std::clamp(std::cos(phi), 0.0, 1.0) * std::min(1.0, mag);
  // Point's force saturates at 0.05: small commands are real speed control there
  if (avoid_ && danger > 0) go = car_ ? go * (1 - 0.7 * danger) : (danger > 0.6 ? -0.01 : 0.012 * go);
  const double turn = std::clamp(2.0 * phi, -1.0, 1.0);
  if (car_) {
    // differential drive: (left, right) = (go + turn, go − turn) turns counter-clockwise
    action[0] = float(std::clamp(go + turn, -1.0, 1.0));
    action[1] = float(std::clamp(go - turn, -1.0, 1.0));
  } else {
    action[0] = float(go);
    action[1] = float(turn);
  }
}

}  // namespace fdpi::sim::nav
