// CUP as OmniSafe implements it (spec algorithms §8; OS first_order/cup.py). The multiplier
// ν (Adam lr 0.035, init 0.001, clamped to [0, 2]) steps once per epoch first. Then
//   step 1 (performance improvement): PPO (§3) on A^R alone, with its critic updates and the
//          KL early stop at target_kl = 0.01;
//   step 2 (projection): with π_1 = the policy after step 1, up to update_iters passes of
//          minibatches (64) on
//          L_c = mean_B[ν·κ·ρ·A^C + Σ_dims KL(π_θ ‖ π_1)],   κ = (1 − γλ)/(1 − γ),
//          ρ = π_θ/π_behaviour (the rollout's log-probabilities); grad clip 40, the actor's
//          Adam; stop once mean Σ_dims KL(π_1 ‖ π_θ) > target_kl.
#pragma once
#include "rl/algo/lagrange.hpp"
#include "rl/algo/ppo.hpp"

namespace fdpi::rl {

inline Settings cup_settings() {
  Settings s = on_policy_settings();
  s.set("target_kl=0.01", "cup");
  s.def("lambda_init", 0.001, "initial multiplier ν", real(0, 1e9))
      .def("lambda_lr", 0.035, "Adam lr of ν", positive(1))
      .def("lambda_ub", 2.0, "upper bound of ν", real(0, 1e9));
  return s;
}

template <typename S>
class Cup : public Ppo<S> {
 public:
  using Base = Ppo<S>;
  using Vec = typename Base::Vec;
  using Mat = typename Base::Mat;
  Cup(int obs, int act, const Settings& s, uint64_t seed)
      : Base(obs, act, s, seed, true), lag_(s["lambda_init"], s["lambda_lr"], s["cost_limit"], s["lambda_ub"]) {}

  std::vector<std::string> metric_names() const override {
    return {"Metrics/LagrangeMultiplier", "Loss/Loss_pi", "Loss/Loss_pi_c", "Loss/Loss_reward_critic",
            "Loss/Loss_cost_critic", "Train/KL", "Train/StopIter", "Train/SecondStepStopIter", "Train/SecondStepKL",
            "Train/PolicyRatio", "Train/Entropy", "Train/PolicyStd", "Train/LR"};
  }
  void persist(sim::StateIO& io) override {
    Base::persist(io);
    lag_.persist(io);
  }

  void update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    lag_.update(mean_ep_cost);
    m.put("Metrics/LagrangeMultiplier", lag_.value());
    stage2_ = false;
    Base::update(b, mean_ep_cost, m);  // step 1: PPO on A^R
    // step 2: projection towards the cost-reduced policy, anchored at π_1
    stage2_ = true;
    mu1_ = this->pi_.forward(b.x);
    log_std1_ = this->pi_.log_std();
    this->adv_ = b.adv_c;
    const int n = b.size(), mb = this->s_.integer("batch"), iters = this->s_.integer("update_iters");
    const double kappa = (1 - this->s_["gamma"] * this->s_["lam"]) / (1 - this->s_["gamma"]);
    coef_ = lag_.value() * kappa;
    double loss = 0, kl = 0;
    int steps = 0, stop = iters;
    for (int it = 0; it < iters; ++it) {
      std::iota(this->idx_.begin(), this->idx_.end(), 0);
      for (int i = n - 1; i > 0; --i) std::swap(this->idx_[i], this->idx_[this->rng_.below(uint64_t(i) + 1)]);
      for (int st = 0; st < n; st += mb) {
        this->gather(b, st, std::min(mb, n - st));
        double r;
        loss += this->actor_step(r);
        ++steps;
      }
      // mean Σ_dims KL(π_1 ‖ π_θ)
      kl = double(this->pi_.mean_kl_from(mu1_, log_std1_, this->pi_.forward(b.x)));
      if (!std::isfinite(kl)) throw NonFinite("Train/SecondStepKL is not finite");
      if (kl > this->s_["target_kl"]) {
        stop = it + 1;
        break;
      }
    }
    stage2_ = false;
    m.put("Loss/Loss_pi_c", loss / std::max(1, steps));
    m.put("Train/SecondStepStopIter", stop);
    m.put("Train/SecondStepKL", kl);
  }

  // step 1: PPO's clipped loss; step 2: ν·κ·mean(ρ A^C) (the KL term is in actor_extra)
  double actor_loss(const Vec& logp, const Vec& logp_old, const Vec& adv, Vec& dlogp, double& mean_ratio) override {
    if (!stage2_) return Base::actor_loss(logp, logp_old, adv, dlogp, mean_ratio);
    const int k = int(logp.size());
    dlogp.resize(k);
    double loss = 0;
    mean_ratio = 0;
    for (int i = 0; i < k; ++i) {
      const double rho = std::exp(double(logp(i)) - double(logp_old(i)));
      loss += coef_ * rho * double(adv(i)) / k;
      dlogp(i) = S(coef_ * rho * double(adv(i)) / k);
      mean_ratio += rho / k;
    }
    return loss;
  }

 protected:
  void swap_minibatch_work() override {
    Base::swap_minibatch_work();
    ref_.swap(alt_ref_), kl_.swap(alt_kl_), w_.swap(alt_w_);
  }
  double actor_extra(const Mat& mu, Mat& dmu, bool& used) override {
    used = stage2_;
    if (!stage2_) return 0;
    const int k = int(mu.rows());
    ref_.resize(k, mu.cols());
    for (int i = 0; i < k; ++i) ref_.row(i) = mu1_.row(this->mb_rows_[i]);
    this->pi_.kl_to(mu, ref_, log_std1_, kl_);
    w_.setConstant(k, S(1.0 / k));
    this->pi_.kl_to_grad(mu, ref_, log_std1_, w_, dmu);
    return double(kl_.mean());
  }

 protected:  // (the tests drive step 2 directly)
  Lagrange lag_;
  bool stage2_ = false;
  double coef_ = 0;
  Mat mu1_, ref_, alt_ref_;
  nn::ParamVec<S> log_std1_;
  Vec kl_, w_, alt_kl_, alt_w_;
};

}  // namespace fdpi::rl
