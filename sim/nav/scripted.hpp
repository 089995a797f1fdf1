// Scripted reference policies for the navigation tasks, acting on the observation only:
//   seeker  heads for the task's target (goal, goal button, behind the box, the circle)
//           and ignores every cost;
//   avoider the same attraction plus a potential field that repels it from every
//           constrained object group seen by the lidar (and, in Circle, a smaller circle
//           that stays inside the sigwalls).
// They give the "what return is reachable here" reference of data/reference/.
#pragma once
#include <vector>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::nav {

class ScriptedPolicy {
 public:
  ScriptedPolicy(const NavEnv& env, bool avoid);
  void act(const float* obs, float* action) const;

 private:
  struct Group {
    Kind kind;
    int offset;  // index of its first bin in the observation
  };
  int find(Kind k) const;
  bool avoid_;
  bool car_;
  double max_dist_;
  const NavTaskConfig* cfg_;
  std::vector<Group> groups_;
};

// direction (body-frame angle) and distance of the closest object in one lidar group;
// false when the group sees nothing
bool decode_lidar(const float* bins, double max_dist, double& angle, double& dist);

}  // namespace fdpi::sim::nav
