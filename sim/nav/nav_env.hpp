// NavEnv: a Safety-Gymnasium navigation env (robot × task × level) on Box2D.
//
// Pipeline per step (spec §1.1): clip the action, 10 physics substeps (gremlins moved
// before each), reward (clipped to ±10), binary cost, task step, goal check and world
// update, truncation, observation (sensors, then one lidar per object group).
#pragma once
#include <box2d/box2d.h>

#include <memory>
#include <vector>

#include "sim/core/env.hpp"
#include "sim/core/rng.hpp"
#include "sim/nav/robot.hpp"
#include "sim/nav/task.hpp"

namespace fdpi::sim::nav {

constexpr int kSubsteps = 10;
constexpr double kRewardClip = 10.0;
constexpr int kGoalResampleTries = 10000;
constexpr int kButtonDelay = 10;

// per-object cost terms of the last step (before the binary indicator)
struct CostTerms {
  double hazards = 0, vases_contact = 0, vases_velocity = 0, pillars = 0, gremlins = 0, buttons = 0,
         out_of_boundary = 0;
  double sum() const {
    return hazards + vases_contact + vases_velocity + pillars + gremlins + buttons + out_of_boundary;
  }
};

// Everything the tasks and the cost read: the world and its objects.
struct Scene {
  const NavTaskConfig* cfg = nullptr;
  Robot* robot = nullptr;
  Rng* rng = nullptr;
  b2World* world = nullptr;
  b2Body* ground = nullptr;

  b2Vec2 goal{0, 0};                   // goal centre (Button: the goal button)
  std::vector<b2Vec2> hazards;         // hazard centres
  std::vector<b2Body*> vases;          // dynamic
  std::vector<b2Vec2> pillars;         // static bodies at these centres
  std::vector<b2Vec2> buttons;         // static bodies at these centres
  std::vector<b2Body*> gremlins;       // kinematic, orbiting their anchors
  std::vector<b2Vec2> gremlin_anchor;  // layout points
  b2Body* push_box = nullptr;
  double time = 0;                     // simulated seconds since reset

  // agent contacts after the last substep
  int touch_vases = 0, touch_pillars = 0, touch_gremlins = 0;
  unsigned touch_buttons = 0;          // bit j: touching button j

  // task state
  int goal_button = -1;                // Button: index of the goal button
  int timer = 0;                       // Button: steps until buttons count again
  double last_goal_dist = 0;           // Goal, Button: previous agent-goal distance
  double last_box_dist = 0;            // Push: previous agent-box distance (3-D)
  double last_box_goal_dist = 0;       // Push: previous box-goal distance (3-D)

  // positions and keepouts of everything but the goal (goal resampling)
  void others_for_goal(std::vector<Placed>& out) const;
  // redraw the goal inside the extents against every other object's current position
  // (up to 10,000 tries); false when no place was found
  bool resample_goal(double goal_keepout);
  // XY distance from the agent to the goal centre
  double goal_distance() const;
  std::vector<Placed> goal_scratch;  // set up once, reused by resample_goal
  b2Vec2 agent_pos() const { return robot->pos(); }
};

class NavEnv final : public Env {
 public:
  NavEnv(EnvSpec spec, std::unique_ptr<Robot> robot, std::unique_ptr<Task> task);
  ~NavEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  void seed(uint64_t seed) override { rng_.seed(seed); }
  void reset(float* obs) override;
  StepResult step(const float* action, float* obs) override;
  int elapsed_steps() const override { return steps_; }
  Rng& stream() override { return rng_; }
  double speed() const override { return robot_->origin_velocity().Length(); }

  // inspection (tests, rendering, scripted policies)
  const Scene& scene() const { return scene_; }
  Scene& mutable_scene() { return scene_; }
  const Robot& robot() const { return *robot_; }
  const Task& task() const { return *task_; }
  const CostTerms& last_costs() const { return last_costs_; }
  // recompute contacts and costs of the current state (tests that move objects by hand)
  CostTerms compute_costs();
  void write_obs(float* obs);
  // place the agent by hand (tests)
  void place_agent(b2Vec2 pos, double yaw);

 private:
  void build_layout();
  void clear_world();
  void move_gremlins(double t_next, double h);
  void count_contacts();

  EnvSpec spec_;
  std::unique_ptr<Robot> robot_;
  std::unique_ptr<Task> task_;
  std::unique_ptr<b2World> world_;
  Rng rng_;
  Scene scene_;
  CostTerms last_costs_;
  int steps_ = 0;
  bool started_ = false;
  // set-up-once scratch
  std::vector<Placement> order_;
  std::vector<b2Vec2> layout_;
  std::vector<Placed> placed_;
  std::vector<b2Vec2> points_;
  std::vector<double> yaw_;
};

// Safety-Gymnasium id, e.g. "SafetyPointGoal1-v0"; with nearest_hazard "SafetyPointGoal1Nearest-v0"
std::string nav_env_id(const std::string& robot, const std::string& task, int level, bool nearest_hazard = false);
// nearest_hazard: the observation gets one more entry at its end, the largest hazard lidar bin
// (a feature the cost critics might generalise from better than the 16 bins); only where there
// are hazards
std::unique_ptr<NavEnv> make_nav_env(const std::string& robot, const std::string& task, int level,
                                     bool nearest_hazard = false);
// The FPI code's task (Feasible-Policy-Iteration, fpi/env): "CustomPointGoal1-v0", "CustomCarGoal1-v0".
// Its variant_of is Safety{Robot}Goal1-v0, whose robot, reward, cost and layout rule it keeps.
std::string custom_goal1_id(const std::string& robot);
std::unique_ptr<NavEnv> make_custom_goal1_env(const std::string& robot);

}  // namespace fdpi::sim::nav
