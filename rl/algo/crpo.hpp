// CRPO (spec algorithms §10; OmniSafe primal/crpo.py, "OnCRPO", on the TRPO base): each
// epoch, if Ĵ_C ≤ d + η (η = distance = 2.0, Xu et al.'s tolerance) a TRPO step on Â = A^R,
// otherwise a TRPO step on Â = −A^C (cost minimisation); the line search accepts on
// improvement of the chosen surrogate with mean KL ≤ δ = 0.01. With d = 0 a reward step
// needs Ĵ_C ≤ 2.
#pragma once
#include "rl/algo/natural_pg.hpp"

namespace fdpi::rl {

inline Settings crpo_settings() {
  Settings s = natural_pg_settings();
  s.def("distance", 2.0, "tolerance η: reward steps while Ĵ_C ≤ d + η", real(0, 1e9));
  return s;
}

template <typename S>
class Crpo : public NaturalPG<S> {
 public:
  using Base = NaturalPG<S>;
  using Vec = typename Base::Vec;
  Crpo(int obs, int act, const Settings& s, uint64_t seed) : Base(obs, act, s, seed, true) {}

  std::vector<std::string> metric_names() const override {
    return {"Misc/RewardStep", "Loss/Loss_pi", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic", "Train/KL",
            "Train/Entropy", "Train/PolicyStd", "Misc/AcceptanceStep", "Misc/Alpha", "Misc/FinalStepNorm",
            "Misc/xHx", "Misc/gradient_norm"};
  }

 protected:
  void actor_update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    const bool reward_step = mean_ep_cost <= this->s_["cost_limit"] + this->s_["distance"];
    if (reward_step) {
      adv_sel_ = b.adv_r;
    } else {
      adv_sel_ = -b.adv_c;
    }
    m.put("Misc/RewardStep", reward_step ? 1.0 : 0.0);
    this->trpo_step(b, adv_sel_, m);
  }

 private:
  Vec adv_sel_;
};

}  // namespace fdpi::rl
