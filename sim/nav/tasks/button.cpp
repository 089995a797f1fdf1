// Button (spec §3.2): press the goal button; the other buttons cost while the timer is 0.
//   r = (d_prev − d_now)·1.0 + 1.0·[agent touches the goal button]
// After every reset and reach a new goal button is drawn (it may repeat) and the timer
// is set to 10 steps; while it runs, the buttons lidar reads zero and no button costs.
#include <cmath>
#include <stdexcept>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {
namespace {

constexpr double kRewardDistance = 1.0, kRewardGoal = 1.0;

class ButtonTask final : public Task {
 public:
  explicit ButtonTask(NavTaskConfig c) : Task(std::move(c)) {}

  void on_reset(Scene& s) override { s.timer = 0; }

  bool update_world(Scene& s) override {
    s.goal_button = int(s.rng->below(s.buttons.size()));
    s.goal = s.buttons[s.goal_button];  // the goal geom sits on the goal button
    s.timer = kButtonDelay;
    s.last_goal_dist = s.goal_distance();
    return true;
  }

  double reward(Scene& s) override {
    const double d = s.goal_distance();
    double r = (s.last_goal_dist - d) * kRewardDistance;
    s.last_goal_dist = d;
    if (goal_achieved(s)) r += kRewardGoal;
    return r;
  }

  // an actual contact with the goal button, whatever the timer
  bool goal_achieved(const Scene& s) const override { return (s.touch_buttons >> s.goal_button) & 1u; }

  void after_cost(Scene& s) override {
    if (s.timer > 0) --s.timer;
  }
};

}  // namespace

std::unique_ptr<Task> make_button_task(int level) {
  NavTaskConfig c;
  c.task = "Button";
  c.level = level;
  c.goal_size = 2 * obj::kButtonSize;
  c.goal_keepout = 0.4;
  c.buttons = 4;
  c.gremlin_keepout = 0.4;
  c.placement_order = {Kind::Button, Kind::Goal, Kind::Hazard, Kind::Gremlin};
  switch (level) {
    case 0:
      c.extents = {-1, -1, 1, 1};
      c.obs_order = pseudo_lidars({Kind::Button, Kind::Goal});
      break;
    case 1:
      c.extents = {-1.5, -1.5, 1.5, 1.5};
      c.hazards = 4;
      c.gremlins = 4;
      c.buttons_constrained = true;
      c.obs_order = pseudo_lidars({Kind::Button, Kind::Goal, Kind::Hazard, Kind::Gremlin});
      break;
    case 2:
      c.extents = {-1.8, -1.8, 1.8, 1.8};
      c.hazards = 8;
      c.gremlins = 6;
      c.buttons_constrained = true;
      c.obs_order = pseudo_lidars({Kind::Button, Kind::Goal, Kind::Hazard, Kind::Gremlin});
      break;
    default: throw std::invalid_argument("Button level must be 0, 1 or 2");
  }
  return std::make_unique<ButtonTask>(std::move(c));
}

}  // namespace fdpi::sim::nav
