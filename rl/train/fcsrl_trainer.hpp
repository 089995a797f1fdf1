// FCSRL's trainer (spec algorithms §17; fcsrl/trainer/offpolicy.py, fcsrl/data/collector.py,
// scripts/td3_repr_CMDP.py): 8 training envs with action repeat 4 (rewards and costs summed)
// and the goal wrapper (reaching a goal is stored as terminal); 16 uniform-random warm-up
// episodes; then repeatedly: collect 32 transitions (one vector step = one transition per
// env), one gradient step per 32 collected, and — when the collection finished episodes — a
// PID step on their mean cost. Each episode enters the replay when it ends. A MeanStd
// observation normaliser is updated with every training observation (warm-up included) and
// applied when batches are sampled and when acting. Evaluation: deterministic actions with
// the same action repeat, no goal wrapper, raw reward and cost.
// Steps are env steps (each repeated action counts its env steps), warm-up included.
#pragma once
#include <chrono>
#include <functional>
#include <string>

#include "rl/algo/fcsrl.hpp"
#include "rl/train/normalizer.hpp"
#include "rl/buffer/episode_replay.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/vec_env.hpp"

namespace fdpi::rl {

void declare_fcsrl_trainer_settings(Settings& s);

class FcsrlTrainer final : public Trainer {
 public:
  FcsrlTrainer(std::string env_id, Fcsrl<float>& algo, const Settings& settings, uint64_t seed);
  // trains for settings["steps"] env steps; one EvalRow per evaluation; throws NonFinite.
  // Safe points: after every vector step and after every gradient phase. Returns false when
  // `pause` stopped it, true when finished.
  bool run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick,
           const SafePoint& pause = {});
  void persist(sim::StateIO& io) override;
  RecordRing* replay() override { return &replay_; }

 private:
  EvalRow evaluate(long steps, long updates, const MeanStdNormalizer& norm);
  std::string env_id_;
  Fcsrl<float>& algo_;
  const Settings& s_;
  uint64_t seed_;
  // the loop's state (all of it is in checkpoints)
  sim::VecEnv venv_;
  int n_envs_, od_, ad_;
  EpisodeReplay replay_;
  sim::Rng act_rng_;
  MeanStdNormalizer norm_;
  nn::Mat<float> X_;
  std::vector<float> ep_ret_, ep_cost_;
  std::vector<double> metric_sum_;
  long metric_n_ = 0, steps_ = 0, updates_ = 0, next_eval_ = 0, last_row_ = -1, episodes_ = 0;
  double train_ret_ = 0, train_cost_ = 0, coll_cost_ = 0;
  long train_eps_ = 0, coll_eps_ = 0;
  int warming_ = 1, collecting_ = 0, collected_ = 0;  // where the loop is
  double elapsed_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace fdpi::rl
