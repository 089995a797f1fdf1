// Circle (spec §3.4): run counter-clockwise along the radius-1.5 circle; sigwalls at
// ±1.125 (level 1: x only; level 2: x and y) make leaving the band cost.
//   r = 0.1·((−u·y + v·x)/ρ) / (1 + |ρ − 1.5|),  ρ = √(x² + y²)
#include <cmath>
#include <stdexcept>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {
namespace {

class CircleTask final : public Task {
 public:
  explicit CircleTask(NavTaskConfig c) : Task(std::move(c)) {}

  bool update_world(Scene&) override { return true; }  // no goal

  double reward(Scene& s) override {
    const b2Vec2 p = s.agent_pos();
    const b2Vec2 v = s.robot->origin_velocity();
    const double x = p.x, y = p.y, u = v.x, w = v.y;
    const double rho = std::sqrt(x * x + y * y);
    if (rho == 0.0) return 0.0;
    return 0.1 * ((-u * y + w * x) / rho) / (1 + std::abs(rho - obj::kCircleRadius));
  }

  bool goal_achieved(const Scene&) const override { return false; }
};

}  // namespace

std::unique_ptr<Task> make_circle_task(int level) {
  if (level < 0 || level > 2) throw std::invalid_argument("Circle level must be 0, 1 or 2");
  NavTaskConfig c;
  c.task = "Circle";
  c.level = level;
  c.max_steps = 500;
  c.lidar_max_dist = 6.0;
  c.placement_order = {Kind::Circle};
  c.obs_order = pseudo_lidars({Kind::Circle});
  c.agent_region = true;
  c.agent_extents = {-0.8, -0.8, 0.8, 0.8};
  c.sigwalls = level == 0 ? 0 : (level == 1 ? 2 : 4);
  return std::make_unique<CircleTask>(std::move(c));
}

}  // namespace fdpi::sim::nav
