// SAC (spec algorithms §12, FDPI algorithm/sac.py): the unconstrained reference point.
//   y_Q  = r + (1−d)γ(min(Q̄1, Q̄2)(x', a') − α log π(a'|x')),  a' ~ π(·|x')
//   L_Qi = mean_B (Q_i(x, u) − y_Q)²
//   L_π  = mean_B (α log π(a|x) − min(Q1, Q2)(x, a)),  a ~ π(·|x) reparameterised
//   L_α  = −log α·(mean log π + H_target),  H_target = −dim(U)
// Update order (§11): targets with pre-update nets → Q steps → π step on the updated
// critics → α step → Polyak on every target.
#pragma once
#include "rl/algo/sac_common.hpp"

namespace fdpi::rl {

inline Settings sac_settings() {
  Settings s;
  declare_sac_settings(s);
  return s;
}

template <typename S>
class Sac : public OffPolicyAlgorithm<S> {
 public:
  using Twin = typename SacCommon<S>::Twin;
  using Reduce = typename SacCommon<S>::Reduce;

  Sac(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : k_(obs_dim, act_dim, s, seed), q1_(k_.make_critic()), q2_(k_.make_critic()) {}

  void act(const Mat<S>& X, const Mat<S>& eps, bool det, Mat<S>& U) override { k_.act(k_.pi(), X, eps, det, U); }

  // SAC target for the batch (noise for a' drawn inside)
  void target(const Batch<S>& b, Vec<S>& y) {
    k_.noise(eps_next_, b.size());
    k_.sac_target(b, b.r, {&q1_, &q2_, Reduce::Min}, eps_next_, y);
  }
  // L_π at the given noise; with grad, fills the policy's gradients
  double policy_loss(const Batch<S>& b, const Mat<S>& eps, bool grad) {
    const S a = S(k_.alpha()), inv = S(1.0 / b.size());
    return k_.policy_loss(
        k_.pi(), b.x, eps, {{&q1_, &q2_, Reduce::Min}},
        [&](Eigen::Index, const S* v, S logp, S* dv, S& dlogp) {
          dv[0] = -inv;
          dlogp = a * inv;
          return (a * logp - v[0]) * inv;
        },
        grad);
  }

  void update(const Batch<S>& b, Metrics& m) override {
    nn::gemm::ThreadsScope team(k_.threads());  // a network alone splits its products over the threads
    target(b, y_);
    nn::Critic<S>* cs[2] = {&q1_, &q2_};
    const Vec<S>* ys[2] = {&y_, &y_};
    double l[2];
    k_.mse_steps(cs, ys, 2, b, nullptr, l);
    const double lq1 = l[0], lq2 = l[1];
    k_.noise(eps_, b.size());
    const double lpi = policy_loss(b, eps_, true);
    const double mean_logp = k_.step_policy_and_alpha();
    q1_.polyak(k_.tau());
    q2_.polyak(k_.tau());
    m.put("Loss/Q", 0.5 * (lq1 + lq2));
    m.put("Loss/pi", lpi);
    m.put("Alpha", k_.alpha());
    m.put("Entropy", -mean_logp);
  }

  std::vector<std::string> metric_names() const override { return {"Loss/Q", "Loss/pi", "Alpha", "Entropy"}; }

  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    return {{"pi", &k_.pi().net().params()}, {"q1", &q1_.net().params()}, {"q2", &q2_.net().params()},
            {"q1_target", &q1_.target().params()}, {"q2_target", &q2_.target().params()}};
  }

  void persist(sim::StateIO& io) override {
    k_.persist(io);
    q1_.persist(io);
    q2_.persist(io);
  }

  SacCommon<S>& common() { return k_; }
  nn::Critic<S>& q1() { return q1_; }
  nn::Critic<S>& q2() { return q2_; }

 private:
  SacCommon<S> k_;
  nn::Critic<S> q1_, q2_;
  Vec<S> y_;
  Mat<S> eps_, eps_next_;
};

}  // namespace fdpi::rl
