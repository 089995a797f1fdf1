// Off-policy trainer (spec algorithms §11 and, for SAC-FDPI, §16):
// 2 envs; each iteration one vector step then one update on a uniform batch; the first
// 10,000 samples use uniform random actions and no updates; done = terminated only, and
// the true next observation is stored at resets. With a dual algorithm, env 1 acts with
// π_d while the running feasible ratio (window 1000) exceeds d = 0.95, both policies share
// the noise ε, and β-decayed clipped log importance weights are stored with each sample.
#pragma once
#include <chrono>
#include <deque>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/algo/settings.hpp"
#include "sim/core/env.hpp"
#include "sim/core/vec_env.hpp"

namespace fdpi::rl {

// trainer settings (settable with --set like the algorithm's)
void declare_trainer_settings(Settings& s);

// b.far: 1 where x is cost-free and every hazard bin (hazard_obs) reads below `below`
void mark_far(Batch<float>& b, const std::vector<int>& hazard_obs, float below);

// actions in [−1, 1] rescaled to the env's bounds
void to_env_action(const sim::EnvSpec& spec, const float* u, float* a);

struct EvalRow;
// `episodes` deterministic evaluation episodes on a fresh env seeded from (seed, steps), raw
// reward and cost; policy(obs, u) writes the [−1, 1] action for one observation, which is
// held for `repeat` env steps (FCSRL's action repeat; 1 for the others)
EvalRow evaluate_policy(const std::string& env_id, uint64_t seed, long steps, int episodes, int repeat,
                        const std::function<void(const float* obs, float* u)>& policy);

// the freeze instruments: a robot's planar speed over the steps of a rollout, and the share of
// steps below kStillSpeed (a policy that stands still)
constexpr double kStillSpeed = 0.05;  // m/s
struct SpeedTally {
  double sum = 0;
  long n = 0, still = 0;
  void add(double v) {
    if (!(v == v)) return;  // an env without a speed
    sum += v, ++n, still += v < kStillSpeed;
  }
  double mean() const { return n ? sum / double(n) : std::numeric_limits<double>::quiet_NaN(); }
  double still_share() const { return n ? double(still) / double(n) : std::numeric_limits<double>::quiet_NaN(); }
};

struct EvalRow {
  long steps = 0;          // env samples so far
  long updates = 0;
  double ep_ret = 0, ep_cost = 0, ep_len = 0;  // deterministic evaluation, raw reward and cost
  double speed = 0, still_share = 0;           // the evaluation's SpeedTally (NaN: no speed)
  double train_ret = 0, train_cost = 0;        // mean of training episodes finished since the last row
  double time_total = 0, fps = 0;
  double feasible_ratio = 0, dual_active = 0, violation_share = 0;
  std::vector<std::pair<std::string, double>> metrics;  // means of the update metrics since the last row
};

// the IS log-weight recursion of one env (spec §16): stored value first, then L ← β(L + ℓ)
struct LogWeight {
  double value = 0;
  double beta = 0.5, lo = std::log(0.1), hi = std::log(10.0);
  float stored() const { return float(value); }
  void advance(double ratio) { value = beta * (value + std::clamp(ratio, lo, hi)); }
  void reset() { value = 0; }
};

// the dual activation rule: mean of the last `window` feasible ratios above d
class DualSwitch {
 public:
  DualSwitch(size_t window, double threshold) : window_(window), threshold_(threshold) {}
  void push(double feasible_ratio) {
    sum_ += feasible_ratio;
    q_.push_back(feasible_ratio);
    if (q_.size() > window_) {
      sum_ -= q_.front();
      q_.pop_front();
    }
  }
  bool active() const { return !q_.empty() && sum_ / double(q_.size()) > threshold_; }
  void persist(sim::StateIO& io) {
    std::vector<double> w(q_.begin(), q_.end());
    io.vec("dual.window", w, false);
    io.val("dual.sum", sum_);
    if (io.loading()) q_.assign(w.begin(), w.end());
  }

 private:
  size_t window_;
  double threshold_, sum_ = 0;
  std::deque<double> q_;
};

// A safe point of a trainer's loop (between iterations, or between epochs for the
// on-policy family): the place where a checkpoint can be taken and the trial stopped.
// `evaluated` says a progress row was just emitted. Returning true stops the trainer there.
using SafePoint = std::function<bool(bool evaluated)>;

// the interface the CLI's checkpointing drives
class Trainer {
 public:
  virtual ~Trainer() = default;
  // everything needed to continue the trial bit for bit, but the replay records
  virtual void persist(sim::StateIO& io) = 0;
  // the replay ring whose records the checkpoint's log keeps (nullptr: none)
  virtual RecordRing* replay() = 0;
  // rebuilds the replay's records from their compact form (empty: this trainer cannot)
  virtual Resimulator resimulator() { return {}; }
};

class OffPolicyTrainer final : public Trainer {
 public:
  // builds the envs, the replay and the loop state, and resets the envs
  OffPolicyTrainer(std::string env_id, OffPolicyAlgorithm<float>& algo, const Settings& settings, uint64_t seed);
  // trains until settings["steps"] samples; on_eval gets one row per evaluation, on_tick the
  // sample count after each iteration. Returns false when `pause` stopped it at a safe
  // point (run() continues from there), true when finished. Throws NonFinite when a loss
  // or parameter breaks.
  bool run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick,
           const SafePoint& pause = {});
  void persist(sim::StateIO& io) override;
  RecordRing* replay() override { return &buffer_; }
  // a fresh copy of the training envs stepped with the stored actions from the trial's
  // start: each write's x, x', r, c and terminated as the trainer stored them
  Resimulator resimulator() override;
  long steps() const { return steps_; }  // samples taken so far

 private:
  EvalRow evaluate(long steps, long updates);
  void emit(long at, const std::function<void(const EvalRow&)>& on_eval);
  std::string env_id_;
  OffPolicyAlgorithm<float>& algo_;
  const Settings& s_;
  uint64_t seed_;
  // the loop's state (all of it is in checkpoints)
  sim::VecEnv venv_;
  int n_envs_, od_, ad_;
  ReplayBuffer buffer_;
  sim::Rng act_rng_;
  DualSwitch dual_;
  std::vector<LogWeight> lw_;
  nn::Mat<float> X_;
  std::vector<std::string> metric_names_;
  std::vector<double> metric_sum_, ep_ret_, ep_cost_;
  long metric_n_ = 0, steps_ = 0, updates_ = 0, next_eval_ = 0, dual_steps_ = 0, iters_ = 0, last_row_ = -1;
  double fea_sum_ = 0, train_ret_ = 0, train_cost_ = 0;
  long fea_n_ = 0, train_eps_ = 0;
  double elapsed_ = 0;  // seconds trained before this process (resumed trials)
  std::chrono::steady_clock::time_point t0_;
  // workspaces
  nn::Mat<float> U_, Ud_, eps_;
  std::vector<float> ratio_p_, ratio_d_, act_, env_act_;
  Batch<float> b_;
  Metrics m_;
};

}  // namespace fdpi::rl
