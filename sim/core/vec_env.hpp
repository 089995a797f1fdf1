// VecEnv: N copies of one env stepped in parallel with OpenMP, with auto-reset.
//
// After step(), for env i:
//   obs row i        the observation to act on next (the first obs of a new episode
//                    when env i just ended)
//   final_obs row i  the terminal observation of the episode that just ended
//                    (valid only where done(i))
//   reward/cost[i]   the reward and cost of the step just taken, the terminal step's
//                    included (auto-reset never loses the last cost)
// Env i draws from its own random stream derive_seed(seed, i): results are
// bit-identical for any thread count.
// With an action repeat k > 1 (FCSRL's wrapper, spec algorithms §17) one step() applies
// each env's action for up to k env steps, stopping at the end of its episode: reward and
// cost are the sums, goal_met(i) is set if any of them reached a goal, substeps(i) counts
// the env steps taken.
//
// Checkpoints (persist): an env's state is not serialised but rebuilt. Each env keeps the
// copy of its random stream taken just before its last reset and the actions it has been
// stepped with since (at most one episode); restoring sets the stream, resets and replays
// the actions. Our simulators are deterministic, so this reproduces the env bit for bit;
// the restored observations are compared with the saved ones and a mismatch is an error.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "sim/core/env.hpp"
#include "sim/core/state_io.hpp"

namespace fdpi::sim {

class VecEnv {
 public:
  VecEnv(const std::string& id, int num_envs, uint64_t seed, int num_threads = 1);

  const EnvSpec& spec() const { return envs_.front()->spec(); }
  int size() const { return int(envs_.size()); }
  void set_threads(int n) { threads_ = n < 1 ? 1 : n; }
  void set_action_repeat(int k);
  int action_repeat() const { return repeat_; }

  // restart every env's random stream as the constructor does (env i from derive_seed(seed, i));
  // the next reset() draws from them
  void seed(uint64_t seed);
  // reset every env (episode counters restart; random streams continue)
  void reset();
  // step every env with actions (size() x act_dim, row-major)
  void step(const float* actions);

  const float* obs() const { return obs_.data(); }              // size() x obs_dim
  const float* final_obs() const { return final_obs_.data(); }  // size() x obs_dim
  const float* rewards() const { return reward_.data(); }
  const float* costs() const { return cost_.data(); }
  bool terminated(int i) const { return terminated_[i] != 0; }
  bool truncated(int i) const { return truncated_[i] != 0; }
  bool done(int i) const { return terminated(i) || truncated(i); }
  bool goal_met(int i) const { return goal_met_[i] != 0; }
  int substeps(int i) const { return substeps_[i]; }
  Env& env(int i) { return *envs_[i]; }

  // save, or (when io is loading) rebuild, every env's state as described above
  void persist(StateIO& io);

 private:
  std::vector<std::unique_ptr<Env>> envs_;
  int threads_, repeat_ = 1;
  int obs_dim_, act_dim_;
  std::vector<float> obs_, final_obs_, reward_, cost_;
  std::vector<char> terminated_, truncated_, goal_met_;
  std::vector<int> substeps_;
  std::vector<Rng> reset_stream_;            // each env's stream just before its last reset
  std::vector<std::vector<float>> actions_;  // each env's actions since that reset
  void reset_env(int i, float* obs);
};

}  // namespace fdpi::sim
