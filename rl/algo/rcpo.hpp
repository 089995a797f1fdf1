// RCPO as OmniSafe implements it (spec algorithms §6; OS naive_lagrange/rcpo.py): each epoch
// the multiplier λ takes its Adam step on −λ(Ĵ_C − d) (lagrange.hpp), then one natural-
// gradient step without line search on the surrogate with Â = (A^R − λA^C)/(1 + λ):
//   θ ← θ_old + √(2δ/(xᵀHx + 1e-8))·x,  x = H⁻¹g,  δ = 0.01
// (The original paper folds λc into the reward of one critic; the benchmark used OmniSafe's.)
#pragma once
#include "rl/algo/lagrange.hpp"
#include "rl/algo/natural_pg.hpp"

namespace fdpi::rl {

inline Settings rcpo_settings() {
  Settings s = natural_pg_settings();
  s.def("lambda_init", 0.001, "initial Lagrange multiplier", real(0, 1e9)).def("lambda_lr", 0.035, "Adam lr of the multiplier", positive(1));
  return s;
}

template <typename S>
class Rcpo : public NaturalPG<S> {
 public:
  using Base = NaturalPG<S>;
  using Vec = typename Base::Vec;
  using VecD = typename Base::VecD;
  Rcpo(int obs, int act, const Settings& s, uint64_t seed)
      : Base(obs, act, s, seed, true), lag_(s["lambda_init"], s["lambda_lr"], s["cost_limit"]) {}

  std::vector<std::string> metric_names() const override {
    return {"Metrics/LagrangeMultiplier", "Loss/Loss_pi", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic",
            "Train/KL", "Train/Entropy", "Train/PolicyStd", "Misc/Alpha", "Misc/FinalStepNorm", "Misc/xHx",
            "Misc/gradient_norm"};
  }
  void persist(sim::StateIO& io) override {
    Base::persist(io);
    lag_.persist(io);
  }

 protected:
  void before_update(double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    lag_.update(mean_ep_cost);
    m.put("Metrics/LagrangeMultiplier", lag_.value());
  }
  void surrogate_advantage(const Vec& adv_r, const Vec& adv_c, Vec& out) override {
    mixed_advantage(adv_r, adv_c, lag_.value(), out);
  }
  void actor_update(const RolloutBatch<S>& b, double, Metrics& m) override {
    VecD &g = this->g_, &x = this->x_, &hx = this->hx_, &step = this->dir_;
    this->surrogate(b, this->adv_, &g);
    this->conjugate_gradient(b, g, x);
    this->fvp(b, x, hx);
    const double xhx = x.dot(hx), alpha = std::sqrt(2 * this->s_["target_kl"] / (xhx + 1e-8));
    step = alpha * x;
    if (!step.allFinite()) throw NonFinite("RCPO's natural-gradient step is not finite");
    this->theta_try_ = this->theta_old_ + step;
    this->set_flat(this->theta_try_);
    m.put("Loss/Loss_pi", -this->surrogate(b, this->adv_));
    m.put("Train/KL", this->mean_kl(b));
    m.put("Misc/Alpha", alpha);
    m.put("Misc/FinalStepNorm", step.norm());
    m.put("Misc/xHx", xhx);
    m.put("Misc/gradient_norm", g.norm());
  }

 private:
  Lagrange lag_;
};

}  // namespace fdpi::rl
