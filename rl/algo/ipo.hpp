// IPO as OmniSafe implements it (spec algorithms §9; OS penalty_function/ipo.py): PPO's
// clipped loss with the penalised advantage
//   Â = (A^R − κ_e·A^C)/(1 + κ_e),   κ_e = κ/(d − Ĵ_C + 1e-8), κ = 0.01,
// and κ_e = penalty_max (1.0) when it is negative (a violation) or above penalty_max — the
// log barrier of Liu et al. without its log (OS issue #223). Defaults: update_iters 10, and
// the per-step reward and cost normalisers on (the only on-policy config with both). With
// the paper's d = 0, κ_e ≡ 1: a fixed penalty Â = (A^R − A^C)/2.
#pragma once
#include "rl/algo/ppo.hpp"

namespace fdpi::rl {

inline Settings ipo_settings() {
  Settings s = on_policy_settings();
  s.set("update_iters=10", "ipo");
  s.def("kappa", 0.01, "barrier weight κ (the 1/t of the log barrier)", positive(1e6))
      .def("penalty_max", 1.0, "upper bound (and violation value) of the penalty κ_e", real(0, 1e6))
      .def("reward_normalize", 1, "standardise per-step rewards by running statistics (1 on)", flag())
      .def("cost_normalize", 1, "standardise per-step costs by running statistics (1 on)", flag());
  return s;
}

template <typename S>
class Ipo : public Ppo<S> {
 public:
  using Base = Ppo<S>;
  using Vec = typename Base::Vec;
  Ipo(int obs, int act, const Settings& s, uint64_t seed) : Base(obs, act, s, seed, true) {}

  std::vector<std::string> metric_names() const override {
    return {"Misc/Penalty", "Loss/Loss_pi", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic", "Train/KL",
            "Train/StopIter", "Train/PolicyRatio", "Train/Entropy", "Train/PolicyStd", "Train/LR"};
  }
  void persist(sim::StateIO& io) override {
    Base::persist(io);
    io.val("ipo.penalty", penalty_);
  }
  // κ_e for an epoch mean episode cost
  double penalty(double mean_ep_cost) const {
    const double pm = this->s_["penalty_max"];
    const double k = this->s_["kappa"] / (this->s_["cost_limit"] - mean_ep_cost + 1e-8);
    return (k < 0 || k > pm) ? pm : k;
  }

 protected:
  void before_update(double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    penalty_ = penalty(mean_ep_cost);
    m.put("Misc/Penalty", penalty_);
  }
  void surrogate_advantage(const Vec& adv_r, const Vec& adv_c, Vec& out) override {
    mixed_advantage(adv_r, adv_c, penalty_, out);
  }

 private:
  double penalty_ = 0;
};

}  // namespace fdpi::rl
