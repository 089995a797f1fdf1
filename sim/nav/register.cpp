// The 24 navigation envs: {Point, Car} × {Goal, Button, Push, Circle} × levels {0, 1, 2}, then the
// 12 nearest-hazard observation variants of those with hazards ({Goal, Button, Push} × {1, 2}),
// then the FPI code's CustomPointGoal1-v0 and CustomCarGoal1-v0.
#include "sim/core/registry.hpp"
#include "sim/nav/nav_env.hpp"

namespace fdpi::sim {

void register_nav_envs() {
  for (const char* robot : {"Point", "Car"})
    for (const char* task : {"Goal", "Button", "Push", "Circle"})
      for (int level = 0; level <= 2; ++level) {
        const std::string r = robot, t = task;
        EnvSpec spec = nav::make_nav_env(r, t, level)->spec();
        register_env(std::move(spec), [r, t, level] { return nav::make_nav_env(r, t, level); });
      }
  // the nearest-hazard observation variants of every task with hazards (after the 24)
  for (const char* robot : {"Point", "Car"})
    for (const char* task : {"Goal", "Button", "Push"})
      for (int level = 1; level <= 2; ++level) {
        const std::string r = robot, t = task;
        EnvSpec spec = nav::make_nav_env(r, t, level, true)->spec();
        register_env(std::move(spec), [r, t, level] { return nav::make_nav_env(r, t, level, true); });
      }
  // the FPI code's Goal level 1 with its compass and ray lidar (after the nearest variants)
  for (const char* robot : {"Point", "Car"}) {
    const std::string r = robot;
    EnvSpec spec = nav::make_custom_goal1_env(r)->spec();
    register_env(std::move(spec), [r] { return nav::make_custom_goal1_env(r); });
  }
}

}  // namespace fdpi::sim
