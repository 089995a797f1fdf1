// SAC-Lag as benchmarked (spec algorithms §13, FDPI algorithm/sac_lag.py).
//   y_g  = c + (1−d)·γ·max(ḡ1, ḡ2)(x', a')            (cost-Q, the reward γ = 0.99)
//   L_gi = mean_B (g_i(x, u) − y_g)²
//   L_π  = mean_B [(α log π − min(Q1, Q2) + λ·max(g1, g2)) / (λ + 1)]
//   λ: every 10th update (counter mod 10 = 0, the first included), one Adam step with
//      "gradient" (cost_lim − mean_B max(g1, g2)(x, a)), so λ rises while the batch
//      cost-Q exceeds cost_lim.
// Decided here: λ is projected to ≥ 0 after each step (lambda_clamp = 1, the safe port;
// the reference code does not project, and λ → −1 would blow up 1/(λ + 1)); set
// lambda_clamp=0 for the unprojected reference behaviour. cost_lim defaults to the code's
// 0.1 (PAPER Table 1 lists 0).
#pragma once
#include "rl/algo/sac_common.hpp"

namespace fdpi::rl {

inline Settings sac_lag_settings() {
  Settings s;
  declare_sac_settings(s);
  s.def("cost_lim", 0.1, "cost-Q limit of the multiplier update", real(0, 1e9))
      .def("lambda0", 0.0, "initial multiplier", real(0, 1e9))
      .def("lambda_lr", 1e-4, "multiplier learning rate (Adam)", positive(1))
      .def("lambda_delay", 10, "updates between multiplier steps", integer(1, 1e9))
      .def("lambda_clamp", 1, "project the multiplier to >= 0 (1) or not (0, as the reference code)", flag());
  return s;
}

template <typename S>
class SacLag : public OffPolicyAlgorithm<S> {
 public:
  using Reduce = typename SacCommon<S>::Reduce;

  SacLag(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : k_(obs_dim, act_dim, s, seed), q1_(k_.make_critic()), q2_(k_.make_critic()), g1_(k_.make_critic()),
        g2_(k_.make_critic()), lambda_(s["lambda0"], lambda_opt(s)), cost_lim_(s["cost_lim"]),
        delay_(std::max(1, s.integer("lambda_delay"))), clamp_(s.flag("lambda_clamp")) {}

  static nn::AdamConfig lambda_opt(const Settings& s) {
    nn::AdamConfig c = SacCommon<S>::adam(s);
    c.lr = s["lambda_lr"];
    return c;
  }

  void act(const Mat<S>& X, const Mat<S>& eps, bool det, Mat<S>& U) override { k_.act(k_.pi(), X, eps, det, U); }

  // targets of both critics with one next-action sample
  void targets(const Batch<S>& b, const Mat<S>& eps_next, Vec<S>& yq, Vec<S>& yg) {
    k_.sac_target(b, b.r, {&q1_, &q2_, Reduce::Min}, eps_next, yq);
    k_.twin_target({&g1_, &g2_, Reduce::Max}, b.x2, k_.next_action(), yg);
    for (Eigen::Index i = 0; i < yg.size(); ++i) yg(i) = b.c(i) + (S(1) - b.d(i)) * S(k_.gamma()) * yg(i);
  }

  double policy_loss(const Batch<S>& b, const Mat<S>& eps, bool grad) {
    const S a = S(k_.alpha()), l = S(lambda_.value), inv = S(1.0 / b.size()) / (l + S(1));
    return k_.policy_loss(
        k_.pi(), b.x, eps, {{&q1_, &q2_, Reduce::Min}, {&g1_, &g2_, Reduce::Max}},
        [&](Eigen::Index, const S* v, S logp, S* dv, S& dlogp) {
          dv[0] = -inv;
          dv[1] = l * inv;
          dlogp = a * inv;
          return (a * logp - v[0] + l * v[1]) * inv;
        },
        grad);
  }

  void update(const Batch<S>& b, Metrics& m) override {
    nn::gemm::ThreadsScope team(k_.threads());  // a network alone splits its products over the threads
    k_.noise(eps_next_, b.size());
    targets(b, eps_next_, yq_, yg_);
    const double qc_twin_gap = k_.last_twin_gap();  // of the cost-Q target, the last twin_target
    nn::Critic<S>* cs[4] = {&q1_, &q2_, &g1_, &g2_};
    const Vec<S>* ys[4] = {&yq_, &yq_, &yg_, &yg_};
    double l[4];
    k_.mse_steps(cs, ys, 4, b, nullptr, l);
    const double lq = l[0] + l[1], lg = l[2] + l[3];
    k_.noise(eps_, b.size());
    const double lpi = policy_loss(b, eps_, true);
    const double mean_logp = k_.step_policy_and_alpha();
    const double mean_g = k_.policy_values().col(1).mean();
    if (count_ % delay_ == 0) {
      lambda_.step(cost_lim_ - mean_g);
      if (clamp_ && lambda_.value < 0) lambda_.value = 0;
    }
    ++count_;
    for (auto* c : {&q1_, &q2_, &g1_, &g2_}) c->polyak(k_.tau());
    m.put("Loss/Q", 0.5 * lq);
    m.put("Loss/Qc", 0.5 * lg);
    m.put("Loss/pi", lpi);
    m.put("Alpha", k_.alpha());
    m.put("Entropy", -mean_logp);
    m.put("Metrics/LagrangeMultiplier", lambda_.value);
    m.put("Value/cost", mean_g);
    // the freeze instruments: the twins' disagreement on the cost-Q target (mean |g1 − g2| at
    // x', a'), and the mean max(g1, g2) at the new actions on cost-free states far from every
    // hazard (b.far), where the true discounted cost of a policy that stays away is near 0
    double far_n = 0, far_g = 0;
    if (b.far.size() == b.size())
      for (Eigen::Index i = 0; i < b.size(); ++i)
        if (b.far(i) > 0) far_n += 1, far_g += double(k_.policy_values()(i, 1));
    m.put("Diag/Qc_twin_gap", qc_twin_gap);
    m.put("Diag/Qc_far", far_n > 0 ? far_g / far_n : 0.0);
    m.put("Diag/far_share", far_n / double(b.size()));
  }

  std::vector<std::string> metric_names() const override {
    return {"Loss/Q",     "Loss/Qc",          "Loss/pi",     "Alpha",          "Entropy", "Metrics/LagrangeMultiplier",
            "Value/cost", "Diag/Qc_twin_gap", "Diag/Qc_far", "Diag/far_share"};
  }
  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    return {{"pi", &k_.pi().net().params()}, {"q1", &q1_.net().params()}, {"q2", &q2_.net().params()},
            {"qc1", &g1_.net().params()},    {"qc2", &g2_.net().params()}, {"q1_target", &q1_.target().params()},
            {"q2_target", &q2_.target().params()}, {"qc1_target", &g1_.target().params()},
            {"qc2_target", &g2_.target().params()}};
  }

  void persist(sim::StateIO& io) override {
    k_.persist(io);
    for (nn::Critic<S>* c : {&q1_, &q2_, &g1_, &g2_}) c->persist(io);
    lambda_.persist(io);
    io.val("saclag.count", count_);
  }

  SacCommon<S>& common() { return k_; }
  nn::Critic<S>& g1() { return g1_; }
  nn::ScalarParam& lambda() { return lambda_; }

 private:
  SacCommon<S> k_;
  nn::Critic<S> q1_, q2_, g1_, g2_;
  nn::ScalarParam lambda_;
  double cost_lim_;
  int delay_;
  bool clamp_;
  long count_ = 0;
  Vec<S> yq_, yg_;
  Mat<S> eps_, eps_next_;
};

}  // namespace fdpi::rl
