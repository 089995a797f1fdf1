// On-policy trainer (spec algorithms §2.1; OmniSafe adapter/onpolicy_adapter.py with the OS-Y
// fork's per-epoch episode statistics): epochs of steps_per_epoch env steps on one env, the
// env reset at the start of every epoch; a path closes when the env terminates (bootstrap
// 0), times out (V(final obs)) or the epoch ends (V(next obs)); then one update. Actions are
// the Gaussian samples, unclipped in the buffer (the env clips). Episode return and cost
// are the raw, finished episodes of the epoch.
#pragma once
#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <memory>

#include "rl/algo/policy_gradient.hpp"
#include "rl/train/normalizer.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/env.hpp"

namespace fdpi::rl {

struct EpochRow {
  long steps = 0;
  int epoch = 0;
  double ep_ret = 0, ep_cost = 0, ep_len = 0;  // means over the epoch's finished episodes (or the window's)
  int episodes = 0;                            // episodes finished in the epoch
  double value_r = 0, value_c = 0;             // mean V_r, V_c over the epoch's steps
  // the rollout policy's mean planar speed over the epoch's steps and its share of steps below
  // kStillSpeed (NaN where the env has no speed)
  double speed = 0, still_share = 0;
  double time_total = 0, fps = 0;
  std::vector<std::pair<std::string, double>> metrics;
};

class OnPolicyTrainer final : public Trainer {
 public:
  OnPolicyTrainer(const std::string& env_id, OnPolicyAlgorithm<float>& algo, const Settings& s, uint64_t seed);
  // run every epoch, calling on_epoch after each row; the safe points are the epoch ends
  // (the env restarts with every epoch, so no episode is cut by a checkpoint). Returns
  // false when `pause` stopped it, true when finished.
  bool run(const std::function<void(const EpochRow&)>& on_epoch, const SafePoint& pause = {});
  void persist(sim::StateIO& io) override;
  RecordRing* replay() override { return nullptr; }

 private:
  std::string env_id_;
  OnPolicyAlgorithm<float>& algo_;
  Settings s_;
  uint64_t seed_;
  std::unique_ptr<sim::Env> env_;
  sim::Rng noise_;
  RunningNormalizer norm_, rnorm_, cnorm_;
  // the last stat_window finished episodes (return, cost, length), oldest overwritten first
  struct Window {
    std::vector<double> ret, cost, len;
    long count = 0;  // episodes ever added; the next goes to count % size
    void add(double r, double c, double l);
    double mean(const std::vector<double>& v) const;
  } window_;
  int epoch_ = 0;  // epochs done
  long steps_ = 0;
  double elapsed_ = 0;  // seconds trained before this process
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace fdpi::rl
