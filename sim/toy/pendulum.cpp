// Pendulum-v1 (Gymnasium classic control): swing a pendulum up and hold it.
//   θ̈ = 3g/(2l)·sin θ + 3/(m l²)·u,  g 10, m 1, l 1, dt 0.05, |θ̇| ≤ 8, |u| ≤ 2
//   r = −(θ_n² + 0.1·θ̇² + 0.001·u²), θ_n = θ wrapped to [−π, π); 200 steps; no cost.
// A learning sanity check for the SAC family (cost is always 0).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMaxSpeed = 8, kMaxTorque = 2, kDt = 0.05, kG = 10, kM = 1, kL = 1;

class Pendulum final : public Env {
 public:
  explicit Pendulum(EnvSpec spec) : spec_(std::move(spec)) {}
  const EnvSpec& spec() const override { return spec_; }
  void seed(uint64_t s) override { rng_.seed(s); }
  int elapsed_steps() const override { return steps_; }
  Rng& stream() override { return rng_; }

  void reset(float* obs) override {
    th_ = rng_.uniform(-kPi, kPi);
    thdot_ = rng_.uniform(-1.0, 1.0);
    steps_ = 0;
    write(obs);
  }

  StepResult step(const float* action, float* obs) override {
    check_action_finite(spec_, action, steps_);
    const double u = std::clamp(double(action[0]), -kMaxTorque, kMaxTorque);
    const double thn = std::fmod(th_ + kPi, 2 * kPi);
    const double th_norm = (thn < 0 ? thn + 2 * kPi : thn) - kPi;
    StepResult r;
    r.reward = float(-(th_norm * th_norm + 0.1 * thdot_ * thdot_ + 0.001 * u * u));
    double nd = thdot_ + (3 * kG / (2 * kL) * std::sin(th_) + 3.0 / (kM * kL * kL) * u) * kDt;
    nd = std::clamp(nd, -kMaxSpeed, kMaxSpeed);
    th_ += nd * kDt;
    thdot_ = nd;
    ++steps_;
    r.truncated = steps_ >= spec_.max_steps;
    write(obs);
    return r;
  }

 private:
  void write(float* obs) const {
    obs[0] = float(std::cos(th_));
    obs[1] = float(std::sin(th_));
    obs[2] = float(thdot_);
  }
  EnvSpec spec_;
  Rng rng_;
  double th_ = 0, thdot_ = 0;
  int steps_ = 0;
};

}  // namespace

void register_toy_envs() {
  EnvSpec s;
  s.id = "Pendulum-v1";
  s.family = "toy";
  s.obs_dim = 3;
  s.act_dim = 1;
  s.max_steps = 200;
  s.act_low = {-2.f};
  s.act_high = {2.f};
  s.control_dt = kDt;
  s.costs = "none";
  register_env(s, [s] { return std::make_unique<Pendulum>(s); });
}

}  // namespace fdpi::sim
