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
#include <functional>
#include <string>

#include "rl/algo/fcsrl.hpp"
#include "rl/train/normalizer.hpp"
#include "rl/train/off_policy.hpp"

namespace fdpi::rl {

void declare_fcsrl_trainer_settings(Settings& s);

class FcsrlTrainer {
 public:
  FcsrlTrainer(std::string env_id, Fcsrl<float>& algo, const Settings& settings, uint64_t seed);
  // trains for settings["steps"] env steps; one EvalRow per evaluation; throws NonFinite
  void run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick);

 private:
  EvalRow evaluate(long steps, long updates, const MeanStdNormalizer& norm);
  std::string env_id_;
  Fcsrl<float>& algo_;
  const Settings& s_;
  uint64_t seed_;
};

}  // namespace fdpi::rl
