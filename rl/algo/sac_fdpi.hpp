// SAC-FDPI (spec algorithms §16, FDPI algorithm/sac_fpi_dual.py; paper Algorithm 1).
// Primal part: SAC-FPI (§15.1) with every primal loss weighted by w_p = exp(L_d).
// Dual part: twin CDF G_d of the dual policy, the dual policy π_d (no entropy), and the
// multipliers λ3, λ4 of its two KL terms:
//   y_Gd  = c + (1−d)(1−c)γ_c·clip(min Ḡ_d(x', a'_d), 0, 1),  a'_d ~ π_d(·|x')       (eq. 9)
//   L_Gd  = mean_B w_d·(G_d(x, u) − y_Gd)²,  w_d = exp(L_p)
//   L_πd  = −mean_B[w_d·min G_d(x, a_d)] + λ3·K̂_dp + λ4·K̂_pd                          (eq. 12)
//           K̂_dp = mean Σ[log π_d(z_d) − log π_p(z_d)], K̂_pd = mean Σ[log π_p(z_p) − log π_d(z_p)]
//           (single-sample pre-tanh estimates, π_p the freshly updated primal policy)
//   λ3 ← max(0, Adam step with gradient δ − K̂_dp); λ4 likewise with K̂_pd        (eq. 13, code form)
//
// `paper = true` (algorithm id sac-fdpi-paper) swaps in the paper's text where it differs
// from the code: (eq. 8/9/10) the weights also multiply in the current action's ratio
// π_p(u|x)/π_d(u|x) of dual-env samples (and the trainer accumulates undecayed, β = 1);
// (eq. 11) the two-region primal policy loss; (eq. 13) plain projected steps
// λ ← (λ + η(K̂ − δ))₊. Everything else is shared.
#pragma once
#include "rl/algo/sac_fpi.hpp"

namespace fdpi::rl {

// (the paper's variant has the same settings; its trainer defaults differ: is_beta = 1)
inline Settings sac_fdpi_settings() {
  Settings s;
  declare_fpi_settings(s);
  s.def("target_kl", 5.0, "KL bound δ of the dual policy", positive(1e6));
  return s;
}

template <typename S>
class SacFdpi : public OffPolicyAlgorithm<S> {
 public:
  using Reduce = typename SacCommon<S>::Reduce;

  SacFdpi(int obs_dim, int act_dim, const Settings& s, uint64_t seed, bool paper)
      : primal_(obs_dim, act_dim, s, seed), pd_(obs_dim, act_dim, primal_.common().hidden()),
        pd_opt_(pd_.net().num_params(), primal_.common().opt()), gd1_(primal_.common().make_critic()),
        gd2_(primal_.common().make_critic()), lam3_(0.0, primal_.common().opt()), lam4_(0.0, primal_.common().opt()),
        delta_(s["target_kl"]), lr_(s["lr"]), paper_(paper) {
    pd_.net().init_truncated_normal(primal_.common().rng());
    pd_.net().set_precision(primal_.common().precision());
  }

  SacCommon<S>& k() { return primal_.common(); }
  SacFpi<S>& primal() { return primal_; }
  nn::SquashedGaussianPolicy<S>& dual_policy() { return pd_; }
  nn::Critic<S>& gd1() { return gd1_; }
  nn::Critic<S>& gd2() { return gd2_; }
  nn::ScalarParam& lambda3() { return lam3_; }
  nn::ScalarParam& lambda4() { return lam4_; }

  void act(const Mat<S>& X, const Mat<S>& eps, bool det, Mat<S>& U) override { k().act(k().pi(), X, eps, det, U); }
  bool has_dual() const override { return true; }
  double feasible_ratio() const override { return primal_.feasible_ratio(); }
  bool feasibility(const Mat<S>& X, const Mat<S>& U, Vec<S>& g) override { return primal_.feasibility(X, U, g); }

  // both policies under the same noise; per-step pre-tanh log-ratios (the tanh Jacobian
  // cancels at equal z): ℓ_p = log π_d(z_p) − log π_p(z_p), ℓ_d = log π_p(z_d) − log π_d(z_d)
  void act_pair(const Mat<S>& X, const Mat<S>& eps, Mat<S>& Up, Mat<S>& Ud, S* lp, S* ld) override {
    const Eigen::Index B = X.rows();
    k().pi().sample(X, eps);
    Up = k().pi().action();
    zp_ = k().pi().pre_tanh();
    pd_.sample(X, eps);
    Ud = pd_.action();
    dens_a_.resize(B);
    dens_b_.resize(B);
    // under π_p: z_p and z_d
    k().pi().gaussian_log_density(zp_, dens_a_.data());
    k().pi().gaussian_log_density(pd_.pre_tanh(), dens_b_.data());
    dens_c_.resize(B);
    dens_d_.resize(B);
    // under π_d
    pd_.gaussian_log_density(zp_, dens_c_.data());
    pd_.gaussian_log_density(pd_.pre_tanh(), dens_d_.data());
    for (Eigen::Index i = 0; i < B; ++i) {
      lp[i] = dens_c_(i) - dens_a_(i);
      ld[i] = dens_b_(i) - dens_d_(i);
    }
  }

  // importance weights of the batch: w_p = exp(L_d) for the primal losses, w_d = exp(L_p)
  // for the dual ones (paper: times the current action's ratio on dual-env samples)
  void weights(const Batch<S>& b) {
    const Eigen::Index B = b.size();
    wp_.resize(B);
    wd_.resize(B);
    for (Eigen::Index i = 0; i < B; ++i) {
      wp_(i) = std::exp(b.ld(i));
      wd_(i) = std::exp(b.lp(i));
    }
    if (!paper_) return;
    // z = atanh(u) of the stored action, under both current policies
    z_.resize(B, b.u.cols());
    for (Eigen::Index i = 0; i < z_.size(); ++i) {
      const S u = std::clamp(b.u.data()[i], S(-1 + 1e-6), S(1 - 1e-6));
      z_.data()[i] = std::atanh(u);
    }
    k().pi().head(b.x);
    dens_a_.resize(B);
    k().pi().gaussian_log_density(z_, dens_a_.data());
    pd_.head(b.x);
    dens_b_.resize(B);
    pd_.gaussian_log_density(z_, dens_b_.data());
    for (Eigen::Index i = 0; i < B; ++i) {
      const S r = std::exp(std::clamp(dens_a_(i) - dens_b_(i), S(-20), S(20)));  // π_p/π_d at u
      if (b.dual(i) > 0) wp_(i) *= r;
      else wd_(i) /= r;
    }
  }

  // dual CDF target with a'_d ~ π_d(·|x')
  void dual_target(const Batch<S>& b, const Mat<S>& eps_next) {
    pd_.sample(b.x2, eps_next);
    nd_ = pd_.action();
    k().cdf_target(b, {&gd1_, &gd2_, Reduce::Min}, nd_, primal_.gamma_c(), yd_);
  }

  // L_πd at noise eps_d (dual sample) and eps_p (the updated primal's sample); with grad,
  // fills π_d's gradients. kdp/kpd receive the two KL estimates. reuse_head: the primal
  // policy's last forward is its head at b.x with the current parameters.
  double dual_policy_loss(const Batch<S>& b, const Mat<S>& eps_d, const Mat<S>& eps_p, bool grad, double& kdp,
                          double& kpd, bool reuse_head = false) {
    const Eigen::Index B = b.size();
    const S inv = S(1.0 / B), l3 = S(lam3_.value), l4 = S(lam4_.value);
    // the updated primal policy: its sample z_p, and its head at x (the same x as π_d);
    // after the adaptive step the head at x is already there (not computed twice)
    if (reuse_head)
      k().pi().resample(eps_p);
    else
      k().pi().sample(b.x, eps_p);
    zp_ = k().pi().pre_tanh();
    mup_ = k().pi().mean();
    lsp_ = k().pi().log_std();
    double loss = k().policy_eval(
        pd_, b.x, eps_d, {{&gd1_, &gd2_, Reduce::Min}},
        [&](Eigen::Index i, const S* v, S, S* dv, S& dlogp) {
          dlogp = 0;
          dv[0] = -wd_(i) * inv;
          return -wd_(i) * v[0] * inv;
        },
        grad);
    // K̂_dp at z_d, K̂_pd at z_p (pre-tanh Gaussian log-densities)
    const Mat<S>& zd = pd_.pre_tanh();
    dens_a_.resize(B);
    dens_b_.resize(B);
    pd_.gaussian_log_density(zd, dens_a_.data());   // log π_d(z_d)
    pd_.gaussian_log_density(zp_, dens_b_.data());  // log π_d(z_p)
    kdp = kpd = 0;
    const int A = pd_.act_dim();
    dz_.resize(B, A);
    for (Eigen::Index i = 0; i < B; ++i) {
      double lpp_zd = 0, lpp_zp = 0;  // log π_p at z_d and z_p
      for (int j = 0; j < A; ++j) {
        const double sd = std::exp(double(lsp_(i, j)));
        const double ed = (double(zd(i, j)) - mup_(i, j)) / sd, ep = (double(zp_(i, j)) - mup_(i, j)) / sd;
        const double c = double(lsp_(i, j)) + 0.5 * std::log(2 * std::numbers::pi);
        lpp_zd += -0.5 * ed * ed - c;
        lpp_zp += -0.5 * ep * ep - c;
        // d/dz_d of −log π_p(z_d) = (z_d − μ_p)/σ_p²
        dz_(i, j) = S(l3 * inv * S(ed / sd));
      }
      kdp += (double(dens_a_(i)) - lpp_zd) / double(B);
      kpd += (lpp_zp - double(dens_b_(i))) / double(B);
    }
    loss += double(l3) * kdp + double(l4) * kpd;
    if (grad) {
      gauss_.setConstant(B, l3 * inv);    // d/d log π_d(z_d) (reparameterised)
      fixed_.setConstant(B, -l4 * inv);   // d/d log π_d(z_p), z_p fixed
      pd_.net().zero_grad();
      pd_.backward(&k().action_grad(), nullptr, &dz_, gauss_.data(), &zp_, fixed_.data());
    }
    return loss;
  }

  void update(const Batch<S>& b, Metrics& m) override {
    nn::gemm::ThreadsScope team(k().threads());  // a network alone splits its products over the threads
    weights(b);
    // primal: SAC-FPI with w_p (eqs. 9–11)
    primal_.primal_update(b, &wp_, m, paper_);
    // dual CDF (eq. 9 with w_d)
    k().noise(eps_next_, b.size());
    dual_target(b, eps_next_);
    nn::Critic<S>* cs[2] = {&gd1_, &gd2_};
    const Vec<S>* ys[2] = {&yd_, &yd_};
    double l[2];
    k().mse_steps(cs, ys, 2, b, &wd_, l);
    const double lgd = l[0] + l[1];
    // dual policy (eq. 12)
    k().noise(eps_d_, b.size());
    k().noise(eps_p_, b.size());
    double kdp = 0, kpd = 0;
    const double lpd = dual_policy_loss(b, eps_d_, eps_p_, true, kdp, kpd, primal_.policy_head_at_batch());
    pd_opt_.step(pd_.net().params().data(), pd_.net().grads().data());
    // multipliers (eq. 13)
    if (paper_) {
      lam3_.value = std::max(0.0, lam3_.value + lr_ * (kdp - delta_));
      lam4_.value = std::max(0.0, lam4_.value + lr_ * (kpd - delta_));
    } else {
      lam3_.step(delta_ - kdp);
      lam3_.value = std::max(0.0, lam3_.value);
      lam4_.step(delta_ - kpd);
      lam4_.value = std::max(0.0, lam4_.value);
    }
#pragma omp parallel for schedule(static) num_threads(k().threads()) if (k().threads() > 1)
    for (int i = 0; i < 2; ++i) cs[i]->polyak(k().tau());
    m.put("Loss/Gd", 0.5 * lgd);
    m.put("Loss/pi_dual", lpd);
    m.put("KL/dual_primal", kdp);
    m.put("KL/primal_dual", kpd);
    m.put("Lambda3", lam3_.value);
    m.put("Lambda4", lam4_.value);
    m.put("Weight/primal_mean", wp_.mean());
    m.put("Weight/dual_mean", wd_.mean());
  }

  std::vector<std::string> metric_names() const override {
    std::vector<std::string> n = primal_.metric_names();
    for (const char* x : {"Loss/Gd", "Loss/pi_dual", "KL/dual_primal", "KL/primal_dual", "Lambda3", "Lambda4",
                          "Weight/primal_mean", "Weight/dual_mean"})
      n.emplace_back(x);
    return n;
  }
  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    auto p = primal_.parameters();
    p.emplace_back("pi_dual", &pd_.net().params());
    p.emplace_back("gd1", &gd1_.net().params());
    p.emplace_back("gd2", &gd2_.net().params());
    p.emplace_back("gd1_target", &gd1_.target().params());
    p.emplace_back("gd2_target", &gd2_.target().params());
    return p;
  }
  void persist(sim::StateIO& io) override {
    primal_.persist(io);
    pd_.persist(io);
    pd_opt_.persist(io);
    gd1_.persist(io);
    gd2_.persist(io);
    lam3_.persist(io);
    lam4_.persist(io);
  }
  const Vec<S>& primal_weights() const { return wp_; }
  const Vec<S>& dual_weights() const { return wd_; }

 private:
  SacFpi<S> primal_;
  nn::SquashedGaussianPolicy<S> pd_;
  nn::Adam<S> pd_opt_;
  nn::Critic<S> gd1_, gd2_;
  nn::ScalarParam lam3_, lam4_;
  double delta_, lr_;
  bool paper_;
  Vec<S> wp_, wd_, yd_, dens_a_, dens_b_, dens_c_, dens_d_, gauss_, fixed_;
  Mat<S> zp_, z_, nd_, mup_, lsp_, dz_, eps_next_, eps_d_, eps_p_;
};

}  // namespace fdpi::rl
