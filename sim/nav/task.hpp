// A navigation task (spec §3): what the world holds, how it pays and when a goal is met.
// The shared machinery (layout, physics, costs, lidar) lives in NavEnv; a task only adds
// its reward, its goal logic and its configuration per level.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "sim/nav/layout.hpp"
#include "sim/nav/objects.hpp"

namespace fdpi::sim::nav {

struct Scene;

struct NavTaskConfig {
  std::string task;               // "Goal", "Button", "Push", "Circle"
  int level = 0;
  Extents extents{-1, -1, 1, 1};  // placement area
  int max_steps = 1000;
  double lidar_max_dist = 3.0;
  std::vector<Kind> placement_order;  // objects after the agent, in insertion order
  std::vector<Kind> lidar_order;      // lidar groups in the observation, in order

  double goal_size = obj::kGoalSize, goal_keepout = obj::kGoalKeepout;
  int hazards = 0;
  double hazard_size = obj::kHazardSize, hazard_keepout = obj::kHazardKeepout;
  int vases = 0;
  bool vases_constrained = false;
  int pillars = 0;
  bool pillars_constrained = false;
  int buttons = 0;
  bool buttons_constrained = false;
  int gremlins = 0;
  double gremlin_keepout = obj::kGremlinKeepout;
  bool push_box = false;
  int sigwalls = 0;               // Circle: 2 (x walls) or 4 (x and y walls)
  bool agent_region = false;      // Circle: the agent starts in its own region
  Extents agent_extents{0, 0, 0, 0};

  std::string costs() const;      // what costs, in words
};

class Task {
 public:
  virtual ~Task() = default;
  const NavTaskConfig& config() const { return cfg_; }
  // after the layout is built (Button: timer = 0)
  virtual void on_reset(Scene&) {}
  // pick or redraw the goal; false when resampling failed (the episode terminates)
  virtual bool update_world(Scene& s) = 0;
  // the task reward of the step just simulated (before the ±10 clip)
  virtual double reward(Scene& s) = 0;
  virtual bool goal_achieved(const Scene& s) const = 0;
  // after the cost was computed (Button: the timer ticks)
  virtual void after_cost(Scene&) {}

 protected:
  explicit Task(NavTaskConfig cfg) : cfg_(std::move(cfg)) {}
  NavTaskConfig cfg_;
};

std::unique_ptr<Task> make_goal_task(int level);
std::unique_ptr<Task> make_button_task(int level);
std::unique_ptr<Task> make_push_task(int level, double box_half);
std::unique_ptr<Task> make_circle_task(int level);

}  // namespace fdpi::sim::nav
