#include "sim/core/vec_env.hpp"

#include <algorithm>
#include <cstring>
#include <exception>
#include <string>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::sim {

VecEnv::VecEnv(const std::string& id, int num_envs, uint64_t seed, int num_threads)
    : threads_(num_threads < 1 ? 1 : num_threads) {
  if (num_envs < 1) throw std::invalid_argument("VecEnv: num_envs must be >= 1");
  for (int i = 0; i < num_envs; ++i) envs_.push_back(make_env(id));
  this->seed(seed);
  obs_dim_ = spec().obs_dim;
  act_dim_ = spec().act_dim;
  obs_.assign(size_t(num_envs) * obs_dim_, 0.f);
  final_obs_.assign(size_t(num_envs) * obs_dim_, 0.f);
  reward_.assign(num_envs, 0.f);
  cost_.assign(num_envs, 0.f);
  terminated_.assign(num_envs, 0);
  truncated_.assign(num_envs, 0);
  goal_met_.assign(num_envs, 0);
  substeps_.assign(num_envs, 0);
  reset_stream_.resize(num_envs);
  actions_.resize(num_envs);
  for (auto& a : actions_) a.reserve(size_t(spec().max_steps + 1) * act_dim_);
}

void VecEnv::seed(uint64_t seed) {
  for (size_t i = 0; i < envs_.size(); ++i) envs_[i]->seed(derive_seed(seed, uint64_t(i)));
}

void VecEnv::reset_env(int i, float* obs) {
  reset_stream_[i] = envs_[i]->stream();
  actions_[i].clear();
  envs_[i]->reset(obs);
}

void VecEnv::set_action_repeat(int k) {
  if (k < 1) throw std::invalid_argument("VecEnv: action repeat must be >= 1 (got " + std::to_string(k) + ")");
  repeat_ = k;
}

void VecEnv::reset() {
  const int n = size();
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (int i = 0; i < n; ++i) reset_env(i, &obs_[size_t(i) * obs_dim_]);
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
}

void VecEnv::step(const float* actions) {
  const int n = size();
  // refuse non-finite actions before any env moves
  for (int i = 0; i < n; ++i)
    check_action_finite(spec(), actions + size_t(i) * act_dim_, envs_[i]->elapsed_steps());

  std::exception_ptr error;
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (int i = 0; i < n; ++i) {
    try {
      float* o = &obs_[size_t(i) * obs_dim_];
      float reward = 0.f, cost = 0.f;
      bool goal = false;
      StepResult r;
      int k = 0;
      while (k < repeat_) {
        const float* a = actions + size_t(i) * act_dim_;
        r = envs_[i]->step(a, o);
        actions_[i].insert(actions_[i].end(), a, a + act_dim_);
        ++k;
        reward += r.reward;
        cost += r.cost;
        goal = goal || r.goal_met;
        if (r.terminated || r.truncated) break;
      }
      reward_[i] = reward;
      cost_[i] = cost;
      terminated_[i] = r.terminated;
      truncated_[i] = r.truncated;
      goal_met_[i] = goal;
      substeps_[i] = k;
      if (r.terminated || r.truncated) {
        // keep the terminal observation, then start the next episode in place
        std::memcpy(&final_obs_[size_t(i) * obs_dim_], o, sizeof(float) * obs_dim_);
        reset_env(i, o);
      }
    } catch (...) {
#pragma omp critical(fdpi_vec_env_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

void VecEnv::persist(StateIO& io) {
  const int n = size();
  for (int i = 0; i < n; ++i) {
    io.val("env.stream", reset_stream_[i]);
    io.vec("env.actions", actions_[i], false);
  }
  io.vec("env.obs", obs_);
  if (!io.loading()) return;
  std::vector<float> o(obs_dim_);
  for (int i = 0; i < n; ++i) {
    if (actions_[i].size() % size_t(act_dim_) != 0) throw StateError("checkpoint: env action log is malformed");
    envs_[i]->stream() = reset_stream_[i];
    envs_[i]->reset(o.data());
    const size_t steps = actions_[i].size() / act_dim_;
    for (size_t t = 0; t < steps; ++t) {
      const StepResult r = envs_[i]->step(&actions_[i][t * act_dim_], o.data());
      if ((r.terminated || r.truncated) && t + 1 < steps)
        throw StateError("checkpoint: env " + std::to_string(i) + " ended its episode while its actions were replayed");
    }
    if (std::memcmp(o.data(), &obs_[size_t(i) * obs_dim_], sizeof(float) * obs_dim_) != 0)
      throw StateError("checkpoint: env " + std::to_string(i) + " of " + spec().id +
                       " replayed to a different observation (the simulator is not deterministic here, or the "
                       "checkpoint comes from another binary)");
  }
  std::fill(terminated_.begin(), terminated_.end(), 0);
  std::fill(truncated_.begin(), truncated_.end(), 0);
}

}  // namespace fdpi::sim
