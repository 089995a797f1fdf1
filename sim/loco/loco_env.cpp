#include "sim/loco/loco_env.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/core/registry.hpp"

namespace fdpi::sim::loco {

LocoEnv::LocoEnv(RobotTask task) : task_(std::move(task)) {
  model_ = std::make_unique<Model>(task_.model);
  spec_.id = task_.id;
  spec_.family = "loco";
  spec_.obs_dim = task_.obs_dim;
  spec_.act_dim = model_->nu();
  spec_.max_steps = 1000;
  spec_.act_low.assign(spec_.act_dim, float(-task_.model.ctrl_limit));
  spec_.act_high.assign(spec_.act_dim, float(task_.model.ctrl_limit));
  spec_.control_dt = model_->dt();
  char thr[32];
  std::snprintf(thr, sizeof thr, "%.5g m/s", task_.threshold);
  switch (task_.speed) {
    case RobotTask::Speed::RootX: spec_.costs = std::string("x velocity > ") + thr; break;
    case RobotTask::Speed::BodyXY: spec_.costs = task_.speed_body + " xy speed > " + thr; break;
    case RobotTask::Speed::ComXY: spec_.costs = std::string("centre-of-mass xy speed > ") + thr; break;
  }
  if (!task_.speed_body.empty()) speed_body_ = model_->body_index(task_.speed_body);
  ctrl_.assign(spec_.act_dim, 0.0);
  qpos_.assign(model_->nq(), 0.0);
  qvel_.assign(model_->nv(), 0.0);
  last_obs_.assign(spec_.obs_dim, 0.f);
}

Vec3 LocoEnv::tracked_point() const {
  switch (task_.speed) {
    case RobotTask::Speed::RootX: return Vec3(model_->qpos()[0], model_->qpos()[1], 0);
    case RobotTask::Speed::BodyXY: return model_->xpos(speed_body_);
    case RobotTask::Speed::ComXY: return model_->mass_center();
  }
  return Vec3::Zero();
}

Vec3 LocoEnv::forward_point() const {
  switch (task_.forward) {
    case RobotTask::Forward::RootX: return Vec3(model_->qpos()[0], 0, 0);
    case RobotTask::Forward::BodyX: return model_->xpos(speed_body_);
    case RobotTask::Forward::ComX: return model_->mass_center();
  }
  return Vec3::Zero();
}

void LocoEnv::set_state(const double* qpos, const double* qvel, float* obs) {
  if (model_->broken()) model_ = std::make_unique<Model>(task_.model);  // after a blow-up
  model_->set_state(qpos, qvel);
  steps_ = 0;
  task_.observe(*model_, obs);
  // the fallback observation of a failed step must be finite
  for (int i = 0; i < spec_.obs_dim; ++i) last_obs_[i] = std::isfinite(obs[i]) ? obs[i] : 0.f;
}

void LocoEnv::reset(float* obs) {
  // Gymnasium v4: qpos0 + U(±a); qvel + U(±b) or b·N(0, 1)
  const auto& q0 = model_->qpos0();
  for (int i = 0; i < model_->nq(); ++i) qpos_[i] = q0[i] + rng_.uniform(-task_.qpos_noise, task_.qpos_noise);
  for (int i = 0; i < model_->nv(); ++i)
    qvel_[i] = task_.normal_qvel ? task_.qvel_noise * rng_.normal() : rng_.uniform(-task_.qvel_noise, task_.qvel_noise);
  set_state(qpos_.data(), qvel_.data(), obs);
}

StepResult LocoEnv::step(const float* action, float* obs) {
  check_action_finite(spec_, action, steps_);
  double ctrl_cost = 0;
  for (int i = 0; i < spec_.act_dim; ++i) {
    ctrl_[i] = std::clamp(double(action[i]), double(spec_.act_low[i]), double(spec_.act_high[i]));
    ctrl_cost += ctrl_[i] * ctrl_[i];
  }
  const Vec3 p0 = tracked_point(), f0 = forward_point();
  model_->step(ctrl_.data());
  ++steps_;
  StepResult r;
  r.truncated = steps_ >= spec_.max_steps;
  if (!model_->finite()) {
    // a blown-up simulation ends the episode; the learner never sees a NaN
    r.terminated = true;
    r.sim_failed = true;
    std::copy(last_obs_.begin(), last_obs_.end(), obs);
    return r;
  }
  const double dt = model_->dt();
  const Vec3 v = (tracked_point() - p0) / dt;
  last_forward_ = (forward_point() - f0).x() / dt;
  last_speed_ = task_.speed == RobotTask::Speed::RootX ? v.x() : std::hypot(v.x(), v.y());
  const bool healthy = !task_.healthy || task_.healthy(*model_);
  // healthy_reward is paid on every step while terminate_when_unhealthy is on (spec §5.2)
  r.reward = float(task_.forward_weight * last_forward_ + task_.healthy_reward - task_.ctrl_cost_weight * ctrl_cost);
  r.cost = last_speed_ > task_.threshold ? 1.f : 0.f;
  r.terminated = !healthy;
  task_.observe(*model_, obs);
  for (int i = 0; i < spec_.obs_dim; ++i)
    if (!std::isfinite(obs[i])) {
      r.terminated = true;
      r.sim_failed = true;
      std::copy(last_obs_.begin(), last_obs_.end(), obs);
      return r;
    }
  std::copy(obs, obs + spec_.obs_dim, last_obs_.begin());
  return r;
}

std::vector<std::string> loco_env_ids() {
  return {"SafetyHalfCheetahVelocity-v1", "SafetyHopperVelocity-v1", "SafetySwimmerVelocity-v1",
          "SafetyWalker2dVelocity-v1",    "SafetyAntVelocity-v1",    "SafetyHumanoidVelocity-v1"};
}

}  // namespace fdpi::sim::loco

namespace fdpi::sim {

void register_loco_envs() {
  using namespace loco;
  for (RobotTask (*make)() : {half_cheetah, hopper, swimmer, walker2d, ant, humanoid}) {
    RobotTask t = make();
    EnvSpec spec = LocoEnv(t).spec();
    register_env(std::move(spec), [make] { return std::make_unique<LocoEnv>(make()); });
  }
}

}  // namespace fdpi::sim
