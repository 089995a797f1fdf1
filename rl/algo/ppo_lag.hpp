// PPO-Lag (spec algorithms §4; OmniSafe naive_lagrange/ppo_lag.py). Once per epoch, before
// the policy update, the multiplier takes one Adam step on −λ(Ĵ_C − d) and is clamped ≥ 0
// (lagrange.hpp; Ĵ_C = the epoch's mean episode cost, d = cost_limit, 0 in the paper). The
// actor then minimises PPO's clipped loss (ppo.hpp) with the combined advantage
//   Â = (A^R − λ·A^C)/(1 + λ)
// (standardised A^R, mean-centred A^C), the clip applying to the combined advantage.
// With d = 0 the gradient on λ never changes sign: λ only grows (§4 gotcha).
#pragma once
#include "rl/algo/lagrange.hpp"
#include "rl/algo/ppo.hpp"

namespace fdpi::rl {

inline Settings ppo_lag_settings() {
  Settings s = on_policy_settings();
  s.def("lambda_init", 0.001, "initial Lagrange multiplier", real(0, 1e9))
      .def("lambda_lr", 0.035, "Adam lr of the multiplier", positive(1));
  return s;
}

template <typename S>
class PpoLag : public Ppo<S> {
 public:
  using Vec = typename Ppo<S>::Vec;
  PpoLag(int obs, int act, const Settings& s, uint64_t seed)
      : Ppo<S>(obs, act, s, seed, true), lag_(s["lambda_init"], s["lambda_lr"], s["cost_limit"]) {}

  std::vector<std::string> metric_names() const override {
    return {"Metrics/LagrangeMultiplier", "Loss/Loss_pi", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic",
            "Train/KL", "Train/StopIter", "Train/PolicyRatio", "Train/Entropy", "Train/PolicyStd", "Train/LR"};
  }
  void persist(sim::StateIO& io) override {
    Ppo<S>::persist(io);
    lag_.persist(io);
  }
  double lambda() const { return lag_.value(); }

 protected:
  void before_update(double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    lag_.update(mean_ep_cost);
    if (!std::isfinite(lag_.value())) throw NonFinite("Metrics/LagrangeMultiplier is not finite");
    m.put("Metrics/LagrangeMultiplier", lag_.value());
  }
  void surrogate_advantage(const Vec& adv_r, const Vec& adv_c, Vec& out) override {
    mixed_advantage(adv_r, adv_c, lag_.value(), out);
  }

 private:
  Lagrange lag_;
};

}  // namespace fdpi::rl
