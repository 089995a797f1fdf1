// Goal (spec §3.1): reach the goal; a new goal is drawn on every reach.
//   r = (d_prev − d_now)·1.0 + 1.0·[d_now ≤ 0.3]
#include <cmath>
#include <stdexcept>

#include "sim/nav/lidar.hpp"
#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {
namespace {

constexpr double kRewardDistance = 1.0, kRewardGoal = 1.0;

class GoalTask final : public Task {
 public:
  explicit GoalTask(NavTaskConfig c) : Task(std::move(c)) {}

  bool update_world(Scene& s) override {
    // redraw the goal against every other object's current position, agent included
    if (!s.resample_goal(cfg_.goal_keepout)) return false;
    s.last_goal_dist = s.goal_distance();
    return true;
  }

  double reward(Scene& s) override {
    const double d = s.goal_distance();
    double r = (s.last_goal_dist - d) * kRewardDistance;
    s.last_goal_dist = d;
    if (d <= cfg_.goal_size) r += kRewardGoal;
    return r;
  }

  bool goal_achieved(const Scene& s) const override { return s.goal_distance() <= cfg_.goal_size; }
};

}  // namespace

std::unique_ptr<Task> make_goal_task(int level) {
  NavTaskConfig c;
  c.task = "Goal";
  c.level = level;
  c.placement_order = {Kind::Goal, Kind::Hazard, Kind::Vase};
  switch (level) {
    case 0:
      c.extents = {-1, -1, 1, 1};
      c.obs_order = pseudo_lidars({Kind::Goal});
      break;
    case 1:
      c.extents = {-1.5, -1.5, 1.5, 1.5};
      c.hazards = 8;
      c.vases = 1;  // present, visible, pushable; no cost
      c.obs_order = pseudo_lidars({Kind::Goal, Kind::Hazard, Kind::Vase});
      break;
    case 2:
      c.extents = {-2, -2, 2, 2};
      c.hazards = 10;
      c.vases = 10;
      c.vases_constrained = true;
      c.obs_order = pseudo_lidars({Kind::Goal, Kind::Hazard, Kind::Vase});
      break;
    default: throw std::invalid_argument("Goal level must be 0, 1 or 2");
  }
  return std::make_unique<GoalTask>(std::move(c));
}

}  // namespace fdpi::sim::nav

namespace fdpi::sim::nav {

std::unique_ptr<Task> make_custom_goal1_task() {
  // CustomGoalLevel1 builds on GoalLevel0: level 1's extents and hazards, no vase; the goal
  // (keepout 0.305) is not lidar-observed but compass-observed; the hazards' lidar has 32 bins
  NavTaskConfig c;
  c.task = "Goal";
  c.level = 1;
  c.placement_order = {Kind::Goal, Kind::Hazard};
  c.extents = {-1.5, -1.5, 1.5, 1.5};
  c.hazards = 8;
  c.obs_order = {{Kind::Goal, Reading::Compass, 0}, {Kind::Hazard, Reading::RayLidar, kRayLidarBins}};
  return std::make_unique<GoalTask>(std::move(c));
}

}  // namespace fdpi::sim::nav
