// A navigation task (spec §3): what the world holds, how it pays and when a goal is met.
// The shared machinery (layout, physics, costs, lidar) lives in NavEnv; a task only adds
// its reward, its goal logic and its configuration per level.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "sim/nav/layout.hpp"
#include "sim/nav/objects.hpp"

namespace fdpi::sim::nav {

struct Scene;

// How one object group appears in the observation after the robot's sensors (spec §1.7).
enum class Reading : uint8_t {
  PseudoLidar,  // Safety-Gymnasium's 16-bin pseudo-lidar of the objects' centres (spec §1.6)
  Compass,      // the FPI code's compass: body-frame unit vector to the object, then exp(−distance)
  RayLidar,     // the FPI code's hazard lidar: rays cast against the hazards' discs (lidar.hpp)
};

struct ObsGroup {
  Kind kind;
  Reading reading = Reading::PseudoLidar;
  int bins = 16;  // lidar bins (Compass: unused)
  int dim() const { return reading == Reading::Compass ? 3 : bins; }
};

// stock observation groups: one 16-bin pseudo-lidar per kind, in this order
std::vector<ObsGroup> pseudo_lidars(std::initializer_list<Kind> kinds);

struct NavTaskConfig {
  std::string task;               // "Goal", "Button", "Push", "Circle"
  int level = 0;
  Extents extents{-1, -1, 1, 1};  // placement area
  int max_steps = 1000;
  double lidar_max_dist = 3.0;
  std::vector<Kind> placement_order;  // objects after the agent, in insertion order
  std::vector<ObsGroup> obs_order;    // what the observation holds after the sensors, in order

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
// the FPI code's CustomGoal1 (Feasible-Policy-Iteration, fpi/env/task.py): Goal level 1 without the
// vase, the goal seen by a compass with exp(−distance), the hazards by a 32-ray lidar
std::unique_ptr<Task> make_custom_goal1_task();
std::unique_ptr<Task> make_button_task(int level);
std::unique_ptr<Task> make_push_task(int level, double box_half);
std::unique_ptr<Task> make_circle_task(int level);

}  // namespace fdpi::sim::nav
