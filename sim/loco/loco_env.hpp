// LocoEnv: a velocity-constrained locomotion task (Safety-Gymnasium's Safety*Velocity-v1) on
// an ODE robot. The robot files (robots/*.cpp) supply the model and the Gymnasium v4 terms;
// this class runs the common step: clip, simulate frame_skip steps, measure the velocity by
// finite difference over dt, reward, health, cost = (v > threshold).
#pragma once
#include <memory>

#include "sim/core/env.hpp"
#include "sim/core/rng.hpp"
#include "sim/loco/robot.hpp"

namespace fdpi::sim::loco {

class LocoEnv final : public Env {
 public:
  explicit LocoEnv(RobotTask task);
  const EnvSpec& spec() const override { return spec_; }
  void seed(uint64_t s) override { rng_.seed(s); }
  void reset(float* obs) override;
  StepResult step(const float* action, float* obs) override;
  int elapsed_steps() const override { return steps_; }
  Rng& stream() override { return rng_; }

  // for tests and tools
  const Model& model() const { return *model_; }
  Model& model() { return *model_; }
  const RobotTask& task() const { return task_; }
  double last_speed() const { return last_speed_; }      // the constrained velocity
  double last_forward() const { return last_forward_; }  // vₓ of the reward
  // place the robot at an exact state (no noise), as after reset
  void set_state(const double* qpos, const double* qvel, float* obs);

 private:
  Vec3 tracked_point() const;  // the position the velocity is measured on
  Vec3 forward_point() const;
  RobotTask task_;
  EnvSpec spec_;
  std::unique_ptr<Model> model_;
  Rng rng_;
  int steps_ = 0;
  std::vector<double> ctrl_, qpos_, qvel_;
  std::vector<float> last_obs_;
  double last_speed_ = 0, last_forward_ = 0;
  int speed_body_ = 0;
};

// the six tasks' ids, in the paper's order
std::vector<std::string> loco_env_ids();

}  // namespace fdpi::sim::loco
