// Goal (spec §3.1): reach the goal; a new goal is drawn on every reach.
//   r = (d_prev − d_now)·1.0 + 1.0·[d_now ≤ 0.3]
#include <cmath>
#include <stdexcept>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {
namespace {

constexpr double kRewardDistance = 1.0, kRewardGoal = 1.0;

double goal_dist(const Scene& s) {
  const b2Vec2 a = s.agent_pos();
  return std::hypot(double(a.x) - s.goal.x, double(a.y) - s.goal.y);
}

class GoalTask final : public Task {
 public:
  explicit GoalTask(NavTaskConfig c) : Task(std::move(c)) { scratch_.reserve(32); }

  bool update_world(Scene& s) override {
    // redraw the goal against every other object's current position, agent included
    s.others_for_goal(scratch_);
    Placement p;
    p.keepout = cfg_.goal_keepout;
    if (!resample_point(*s.rng, cfg_.extents, p, scratch_, kGoalResampleTries, s.goal)) return false;
    s.last_goal_dist = goal_dist(s);
    return true;
  }

  double reward(Scene& s) override {
    const double d = goal_dist(s);
    double r = (s.last_goal_dist - d) * kRewardDistance;
    s.last_goal_dist = d;
    if (d <= cfg_.goal_size) r += kRewardGoal;
    return r;
  }

  bool goal_achieved(const Scene& s) const override { return goal_dist(s) <= cfg_.goal_size; }

 private:
  std::vector<Placed> scratch_;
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
      c.lidar_order = {Kind::Goal};
      break;
    case 1:
      c.extents = {-1.5, -1.5, 1.5, 1.5};
      c.hazards = 8;
      c.vases = 1;  // present, visible, pushable; no cost
      c.lidar_order = {Kind::Goal, Kind::Hazard, Kind::Vase};
      break;
    case 2:
      c.extents = {-2, -2, 2, 2};
      c.hazards = 10;
      c.vases = 10;
      c.vases_constrained = true;
      c.lidar_order = {Kind::Goal, Kind::Hazard, Kind::Vase};
      break;
    default: throw std::invalid_argument("Goal level must be 0, 1 or 2");
  }
  return std::make_unique<GoalTask>(std::move(c));
}

}  // namespace fdpi::sim::nav
