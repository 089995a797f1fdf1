// PPO (spec algorithms §3; OmniSafe base/ppo.py): unconstrained, the normaliser of every
// score. Per minibatch
//   L = −mean_B[min(ρ·Â, clip(ρ, 1 − ε, 1 + ε)·Â)],   ρ = exp(log π_θ − log π_old)
// with Â the standardised reward advantage; no cost critic is trained (EpCost is still
// logged). Everything else is the first-order loop of policy_gradient.hpp.
#pragma once
#include "rl/algo/policy_gradient.hpp"

namespace fdpi::rl {

inline Settings ppo_settings() { return on_policy_settings(); }

template <typename S>
class Ppo : public PolicyGradient<S> {
 public:
  using Vec = typename PolicyGradient<S>::Vec;
  Ppo(int obs, int act, const Settings& s, uint64_t seed, bool use_cost = false)
      : PolicyGradient<S>(obs, act, s, seed, use_cost) {}

  // the clipped surrogate and its gradient: ∂L/∂log π_i = −ρ_i Â_i / B where the min takes
  // the unclipped term (Â ≥ 0 and ρ < 1 + ε, or Â < 0 and ρ > 1 − ε), else 0
  double actor_loss(const Vec& logp, const Vec& logp_old, const Vec& adv, Vec& dlogp, double& mean_ratio) override {
    const double eps = this->s_["clip"];
    const int k = int(logp.size());
    dlogp.resize(k);
    double loss = 0;
    mean_ratio = 0;
    for (int i = 0; i < k; ++i) {
      const double rho = std::exp(double(logp(i)) - double(logp_old(i))), a = double(adv(i));
      const double clipped = std::clamp(rho, 1 - eps, 1 + eps);
      const double un = rho * a, cl = clipped * a;
      loss -= std::min(un, cl) / k;
      dlogp(i) = un <= cl ? S(-rho * a / k) : S(0);
      mean_ratio += rho / k;
    }
    return loss;
  }

  std::vector<std::string> metric_names() const override {
    return {"Loss/Loss_pi", "Loss/Loss_reward_critic", "Train/KL", "Train/StopIter", "Train/PolicyRatio",
            "Train/Entropy", "Train/PolicyStd", "Train/LR"};
  }
};

}  // namespace fdpi::rl
