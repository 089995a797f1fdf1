// The environment interface every simulator implements (navigation, locomotion, toys).
// Observations and actions are contiguous float rows; step() allocates nothing.
#pragma once
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/core/rng.hpp"

namespace fdpi::sim {

// What the hazard bins of an observation read:
//   Closeness  Safety-Gymnasium's pseudo-lidar, 1 − d/3 of the hazard centres (spec §1.6);
//   Ray        the FPI code's ray lidar, exp(−distance to a hazard's edge along the ray), > 1 inside.
enum class HazardReading : unsigned char { Closeness, Ray };

// The bin reading of a hazard (radius 0.2) whose centre lies at distance d > 0.2 straight along
// the bin's direction: the threshold "every hazard farther than d" compares the bins against.
inline double hazard_reading_at(HazardReading r, double d) {
  constexpr double kLidarMax = 3.0, kHazardRadius = 0.2;
  if (r == HazardReading::Ray) return std::exp(-(d - kHazardRadius));
  return d >= kLidarMax ? 0.0 : 1.0 - d / kLidarMax;
}

struct EnvSpec {
  std::string id;               // e.g. "SafetyPointGoal1-v0"
  std::string family;           // "nav", "loco", "toy"
  int obs_dim = 0;              // flattened observation size
  int act_dim = 0;              // action size
  int max_steps = 0;            // truncation length
  std::vector<float> act_low;   // action bounds (act_dim)
  std::vector<float> act_high;  // action bounds (act_dim)
  double control_dt = 0.0;      // simulated seconds per env step
  std::string costs;            // what costs, in words (e.g. "hazards")
  std::vector<int> hazard_obs;  // observation indices of the hazards' lidar bins (none: no hazards)
  HazardReading hazard_reading = HazardReading::Closeness;  // what those bins read
  std::string variant_of;       // an observation variant's original id ("" for the originals)
};

// the largest hazard lidar reading of an observation (the nearest hazard centre's closeness;
// 0 when no hazard is in range or the env has none)
inline float largest_hazard_bin(const float* obs, const std::vector<int>& hazard_obs) {
  float m = 0.f;
  for (int j : hazard_obs) m = obs[j] > m ? obs[j] : m;
  return m;
}

struct StepResult {
  float reward = 0.f;       // task reward of this step
  float cost = 0.f;         // binary step cost {0, 1}
  bool terminated = false;  // episode ended by the task (no bootstrap)
  bool truncated = false;   // episode ended by the time limit
  bool goal_met = false;    // a goal was reached on this step
  bool sim_failed = false;  // the simulation blew up (non-finite state): terminated, and the
                            // observation returned is the last finite one
};

// Thrown when an action holds NaN or inf; the env is left exactly as it was.
struct BadAction : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const EnvSpec& spec() const = 0;
  // restart this env's random stream; the next reset() draws from it
  virtual void seed(uint64_t seed) = 0;
  // start a new episode and write the first observation (obs_dim)
  virtual void reset(float* obs) = 0;
  // advance one control step; out-of-range actions are clipped, non-finite ones refused
  virtual StepResult step(const float* action, float* obs) = 0;
  // steps taken in the current episode
  virtual int elapsed_steps() const = 0;
  // this env's random stream (reset() and the task draw from it; checkpoints copy it)
  virtual Rng& stream() = 0;
  // the robot's planar speed (m/s) in the current state; NaN where the env has none (only the
  // navigation envs define it: the speed of the robot's body origin)
  virtual double speed() const { return std::numeric_limits<double>::quiet_NaN(); }
};

// Refuses an action with a NaN or inf entry, naming the env and the step.
inline void check_action_finite(const EnvSpec& spec, const float* action, int step) {
  for (int i = 0; i < spec.act_dim; ++i) {
    const float a = action[i];
    if (!(a == a) || a > 3.4e38f || a < -3.4e38f) {
      throw BadAction(spec.id + ": non-finite action[" + std::to_string(i) + "] = " +
                      std::to_string(a) + " at step " + std::to_string(step) +
                      " (actions must be finite; the env was not advanced)");
    }
  }
}

}  // namespace fdpi::sim
