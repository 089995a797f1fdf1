// FOCOPS as OmniSafe implements it (spec algorithms §7; OS first_order/focops.py). The
// multiplier ν (Adam lr 0.035, init 0.001, clamped to [0, 2]) steps once per epoch first;
// then, per minibatch, the actor minimises
//   L = mean_B[(KL_i − ρ_i·Â_i/λ_F)·1[KL_i ≤ η]],   KL_i = Σ_dims KL(π_θ(·|x_i) ‖ π_old(·|x_i))
// with Â = (A^R − νA^C)/(1 + ν), temperature λ_F = focops_lam = 1.5 and the per-state cut-off
// η = focops_eta = 0.02 (the indicator is not differentiated). The critics train in the
// same minibatch loop; KL(old ‖ new) > target_kl stops the passes (§2.4).
#pragma once
#include "rl/algo/lagrange.hpp"
#include "rl/algo/policy_gradient.hpp"

namespace fdpi::rl {

inline Settings focops_settings() {
  Settings s = on_policy_settings();
  s.def("focops_lam", 1.5, "temperature λ of the FOCOPS target policy", positive(1e6))
      .def("focops_eta", 0.02, "per-state KL cut-off η of the indicator", positive(1e6))
      .def("lambda_init", 0.001, "initial multiplier ν", real(0, 1e9))
      .def("lambda_lr", 0.035, "Adam lr of ν", positive(1))
      .def("lambda_ub", 2.0, "upper bound of ν", real(0, 1e9));
  return s;
}

template <typename S>
class Focops : public PolicyGradient<S> {
 public:
  using Base = PolicyGradient<S>;
  using Vec = typename Base::Vec;
  using Mat = typename Base::Mat;
  Focops(int obs, int act, const Settings& s, uint64_t seed)
      : Base(obs, act, s, seed, true), lag_(s["lambda_init"], s["lambda_lr"], s["cost_limit"], s["lambda_ub"]) {}

  std::vector<std::string> metric_names() const override {
    return {"Metrics/LagrangeMultiplier", "Loss/Loss_pi", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic",
            "Train/KL", "Train/StopIter", "Train/PolicyRatio", "Train/Entropy", "Train/PolicyStd", "Train/LR"};
  }
  void persist(sim::StateIO& io) override {
    Base::persist(io);
    lag_.persist(io);
  }
  // the ratio term is folded into actor_extra, where the indicator is known
  double actor_loss(const Vec& logp, const Vec& logp_old, const Vec& adv, Vec& dlogp, double& mean_ratio) override {
    const int k = int(logp.size());
    ratio_.resize(k);
    adv_keep_ = adv;
    mean_ratio = 0;
    for (int i = 0; i < k; ++i) {
      ratio_(i) = S(std::exp(double(logp(i)) - double(logp_old(i))));
      mean_ratio += double(ratio_(i)) / k;
    }
    dlogp.setZero(k);
    return 0;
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
  void swap_minibatch_work() override {
    Base::swap_minibatch_work();
    ratio_.swap(alt_ratio_), adv_keep_.swap(alt_adv_), kl_.swap(alt_kl_), w_.swap(alt_w_), ref_.swap(alt_ref_);
  }
  double actor_extra(const Mat& mu, Mat& dmu, bool& used) override {
    const int k = int(mu.rows());
    ref_.resize(k, mu.cols());
    for (int i = 0; i < k; ++i) ref_.row(i) = this->mu_old_.row(this->mb_rows_[i]);
    this->pi_.kl_to(mu, ref_, this->log_std_old_, kl_);
    const double lam = this->s_["focops_lam"], eta = this->s_["focops_eta"];
    w_.resize(k);
    double loss = 0;
    for (int i = 0; i < k; ++i) {
      const double ind = double(kl_(i)) <= eta ? 1.0 : 0.0;
      loss += (double(kl_(i)) - double(ratio_(i)) * double(adv_keep_(i)) / lam) * ind / k;
      w_(i) = S(ind / k);
      // ∂/∂log π_i of −ρ_i Â_i/λ_F (ρ = exp(log π − log π_old))
      this->dlogp_(i) = S(-double(ratio_(i)) * double(adv_keep_(i)) / lam * ind / k);
    }
    this->pi_.kl_to_grad(mu, ref_, this->log_std_old_, w_, dmu);
    used = true;
    return loss;
  }

 private:
  Lagrange lag_;
  Vec ratio_, adv_keep_, kl_, w_, alt_ratio_, alt_adv_, alt_kl_, alt_w_;
  Mat ref_, alt_ref_;
};

}  // namespace fdpi::rl
