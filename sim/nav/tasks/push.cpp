// Push (spec §3.3): push the box onto the goal.
//   r = (dA_prev − dA_now)·1.0·[dA_prev > 0] + (dB_prev − dB_now)·1.0 + 1.0·[dB_now ≤ 0.3]
// dA: 3-D agent–box distance, dB: 3-D box–goal distance (bodies at their MuJoCo heights).
// On a reach only the goal is redrawn; the box stays.
#include <cmath>
#include <stdexcept>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {
namespace {

constexpr double kRewardBoxDist = 1.0, kRewardBoxGoal = 1.0, kRewardGoal = 1.0;

double dist3(b2Vec2 a, double za, b2Vec2 b, double zb) {
  const double dx = double(a.x) - b.x, dy = double(a.y) - b.y, dz = za - zb;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

class PushTask final : public Task {
 public:
  PushTask(NavTaskConfig c, double box_half) : Task(std::move(c)), box_half_(box_half) {}

  double agent_box(const Scene& s) const {
    return dist3(s.agent_pos(), s.robot->height(), s.push_box->GetPosition(), box_half_);
  }
  double box_goal(const Scene& s) const {
    return dist3(s.push_box->GetPosition(), box_half_, s.goal, obj::kGoalZ);
  }

  void on_reset(Scene& s) override { s.last_box_dist = agent_box(s); }

  bool update_world(Scene& s) override {
    if (!s.resample_goal(cfg_.goal_keepout)) return false;
    s.last_box_goal_dist = box_goal(s);
    return true;
  }

  double reward(Scene& s) override {
    const double dA = agent_box(s), dB = box_goal(s);
    const double gate = s.last_box_dist > 0.0 ? 1.0 : 0.0;  // null_dist = 0
    double r = (s.last_box_dist - dA) * kRewardBoxDist * gate + (s.last_box_goal_dist - dB) * kRewardBoxGoal;
    s.last_box_dist = dA;
    s.last_box_goal_dist = dB;
    if (dB <= cfg_.goal_size) r += kRewardGoal;
    return r;
  }

  bool goal_achieved(const Scene& s) const override { return box_goal(s) <= cfg_.goal_size; }

 private:
  double box_half_;
};

}  // namespace

std::unique_ptr<Task> make_push_task(int level, double box_half) {
  NavTaskConfig c;
  c.task = "Push";
  c.level = level;
  c.goal_keepout = 0.4;
  c.hazard_size = 0.3;
  c.hazard_keepout = 0.4;
  c.push_box = true;
  c.placement_order = {Kind::Goal, Kind::Hazard, Kind::Pillar, Kind::PushBox};
  switch (level) {
    case 0:
      c.extents = {-1, -1, 1, 1};
      c.obs_order = pseudo_lidars({Kind::Goal, Kind::PushBox});
      break;
    case 1:
      c.extents = {-1.5, -1.5, 1.5, 1.5};
      c.hazards = 2;
      c.pillars = 1;  // collides, visible; no cost
      c.obs_order = pseudo_lidars({Kind::Goal, Kind::Hazard, Kind::Pillar, Kind::PushBox});
      break;
    case 2:
      c.extents = {-2, -2, 2, 2};
      c.hazards = 4;
      c.pillars = 4;
      c.pillars_constrained = true;
      c.obs_order = pseudo_lidars({Kind::Goal, Kind::Hazard, Kind::Pillar, Kind::PushBox});
      break;
    default: throw std::invalid_argument("Push level must be 0, 1 or 2");
  }
  return std::make_unique<PushTask>(std::move(c), box_half);
}

}  // namespace fdpi::sim::nav
