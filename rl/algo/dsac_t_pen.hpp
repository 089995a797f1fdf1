// DSAC-T-Pen as benchmarked (spec algorithms §14, FDPI algorithm/dsact_pen.py): the
// distributional critics of DSAC-T with a cost penalty r ← r − 1.0·c.
// Each critic outputs N(μ_i, σ_i²), σ_i = softplus(raw). With a' ~ π(·|x') (the current
// policy; no target policy, no delayed update):
//   σ̄_i ← (1−τ_b)σ̄_i + τ_b·mean_B σ_i                         (running σ, starts at 1)
//   z'_i = μ̄'_i + clip(ε_i, −3, 3)·σ̄'_i at (x', a');  z'_min from the critic with min μ̄'
//   y_μ = r + γ(1−d)(min μ̄' − α log π'),  y_z = r + γ(1−d)(z'_min − α log π')
//   y_b,i = μ_i + clip(y_z − μ_i, −3σ̄_i, 3σ̄_i)
//   L_i = ω_i·mean_B[−sg(y_μ − μ_i)/(s_i² + b)·μ_i − sg((μ_i − y_b,i)² − s_i²)/(s_i³ + b)·σ_i],
//         ω_i = σ̄_i² + b, s_i = sg(max(σ_i, 0)), b = 0.1
//   L_π = mean_B(α log π(a|x) − min(μ_1, μ_2)(x, a)) on the updated critics; auto-α.
#pragma once
#include "rl/algo/sac_common.hpp"

namespace fdpi::rl {

inline Settings dsac_t_pen_settings() {
  Settings s;
  declare_sac_settings(s);
  s.def("penalty", 1.0, "cost penalty: r <- r - penalty * c", real(0, 1e9))
      .def("sample_clip", 3.0, "clip of the target noise and of the boundary (in sigma-bar units)", positive(1e3))
      .def("loss_b", 0.1, "softening b of the variance-based gradient adjustment", real(0, 1e6))
      .def("tau_b", 0.005, "EMA rate of the running sigma-bar", positive(1));
  return s;
}

template <typename S>
class DsacTPen : public OffPolicyAlgorithm<S> {
 public:
  using Reduce = typename SacCommon<S>::Reduce;

  DsacTPen(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : k_(obs_dim, act_dim, s, seed), q1_(k_.make_critic(2)), q2_(k_.make_critic(2)), penalty_(s["penalty"]),
        clip_(s["sample_clip"]), b_(s["loss_b"]), tau_b_(s["tau_b"]) {}

  void act(const Mat<S>& X, const Mat<S>& eps, bool det, Mat<S>& U) override { k_.act(k_.pi(), X, eps, det, U); }

  // targets y_μ, y_z from the target critics at (x', a'), with noise eps_next (actions)
  // and zeta (batch × 2, the critics' sample noise)
  void targets(const Batch<S>& b, const Mat<S>& eps_next, const Mat<S>& zeta) {
    const Eigen::Index B = b.size();
    k_.pi().sample(b.x2, eps_next);
    next_u_ = k_.pi().action();
    next_logp_ = k_.pi().log_prob();
    t1_ = q1_.forward_target(b.x2, next_u_);
    const Mat<S>& t2 = q2_.forward_target(b.x2, next_u_);
    ymu_.resize(B);
    yz_.resize(B);
    const S a = S(k_.alpha()), cl = S(clip_);
    for (Eigen::Index i = 0; i < B; ++i) {
      const S m1 = t1_(i, 0), m2 = t2(i, 0);
      const S s1 = nn::softplus(t1_(i, 1)), s2 = nn::softplus(t2(i, 1));
      const S z1 = m1 + std::clamp(zeta(i, 0), -cl, cl) * s1, z2 = m2 + std::clamp(zeta(i, 1), -cl, cl) * s2;
      const bool first = m1 < m2;  // ties → critic 2
      const S mmin = first ? m1 : m2, zmin = first ? z1 : z2;
      const S r = b.r(i) - S(penalty_) * b.c(i), nd = S(k_.gamma()) * (S(1) - b.d(i));
      ymu_(i) = r + nd * (mmin - a * next_logp_(i));
      yz_(i) = r + nd * (zmin - a * next_logp_(i));
    }
  }

  // critic i's surrogate loss; with grad, fills its gradients. sbar is σ̄_i (already
  // updated). The stop-gradient coefficients are computed from the current outputs unless
  // `frozen`, which reuses those of the previous call (finite-difference tests).
  double critic_loss(nn::Critic<S>& c, const Batch<S>& b, double sbar, bool grad, bool frozen = false) {
    const Eigen::Index B = b.size();
    const Mat<S>& out = c.forward(b.x, b.u);
    Mat<S>& dy_ = c.scratch();  // per critic: the two losses run in parallel
    Eigen::VectorXd& cmu_ = cmu2_[&c == &q2_];
    Eigen::VectorXd& csig_ = csig2_[&c == &q2_];
    dy_.resize(B, 2);
    const double w = sbar * sbar + b_, bound = clip_ * sbar;
    if (!frozen) {
      cmu_.resize(B);
      csig_.resize(B);
    }
    double loss = 0;
    for (Eigen::Index i = 0; i < B; ++i) {
      const double mu = out(i, 0), raw = out(i, 1), sigma = double(nn::softplus(S(raw)));
      if (!frozen) {
        const double s = std::max(sigma, 0.0);
        const double yb = mu + std::clamp(double(yz_(i)) - mu, -bound, bound);
        cmu_(i) = -(double(ymu_(i)) - mu) / (s * s + b_);                 // sg coefficient of μ
        csig_(i) = -((mu - yb) * (mu - yb) - s * s) / (s * s * s + b_);   // sg coefficient of σ
      }
      loss += w * (cmu_(i) * mu + csig_(i) * sigma) / double(B);
      dy_(i, 0) = S(w * cmu_(i) / double(B));
      dy_(i, 1) = S(w * csig_(i) * double(nn::sigmoid(S(raw))) / double(B));  // dσ/draw = sigmoid
    }
    if (grad) {
      c.zero_grad();
      c.backward(dy_);
    }
    return loss;
  }

  double policy_loss(const Batch<S>& b, const Mat<S>& eps, bool grad) {
    const S a = S(k_.alpha()), inv = S(1.0 / b.size());
    return k_.policy_loss(
        k_.pi(), b.x, eps, {{&q1_, &q2_, Reduce::Min, 0}},
        [&](Eigen::Index, const S* v, S logp, S* dv, S& dlogp) {
          dv[0] = -inv;
          dlogp = a * inv;
          return (a * logp - v[0]) * inv;
        },
        grad);
  }

  // running σ̄_i from the online critic's current σ at (x, u)
  void update_sigma_bar(const Batch<S>& b) {
    nn::Critic<S>* cs[2] = {&q1_, &q2_};
    for (int k = 0; k < 2; ++k) {
      const Mat<S>& out = cs[k]->forward(b.x, b.u);
      double mean = 0;
      for (Eigen::Index i = 0; i < out.rows(); ++i) mean += double(nn::softplus(out(i, 1)));
      mean /= double(out.rows());
      sigma_bar_[k] = (1 - tau_b_) * sigma_bar_[k] + tau_b_ * mean;
    }
  }

  void update(const Batch<S>& b, Metrics& m) override {
    nn::gemm::ThreadsScope team(k_.threads());  // a network alone splits its products over the threads
    k_.noise(eps_next_, b.size());
    zeta_.resize(b.size(), 2);
    for (Eigen::Index i = 0; i < zeta_.size(); ++i) zeta_.data()[i] = S(k_.rng().normal());
    targets(b, eps_next_, zeta_);
    update_sigma_bar(b);
    double l[2];
    nn::Critic<S>* cs[2] = {&q1_, &q2_};
#pragma omp parallel for schedule(static) num_threads(k_.threads()) if (k_.threads() > 1)
    for (int i = 0; i < 2; ++i) {
      l[i] = critic_loss(*cs[i], b, sigma_bar_[i], true);
      cs[i]->step();
    }
    const double l1 = l[0], l2 = l[1];
    k_.noise(eps_, b.size());
    const double lpi = policy_loss(b, eps_, true);
    const double mean_logp = k_.step_policy_and_alpha();
    q1_.polyak(k_.tau());
    q2_.polyak(k_.tau());
    m.put("Loss/Q", 0.5 * (l1 + l2));
    m.put("Loss/pi", lpi);
    m.put("Alpha", k_.alpha());
    m.put("Entropy", -mean_logp);
    m.put("SigmaBar", 0.5 * (sigma_bar_[0] + sigma_bar_[1]));
  }

  std::vector<std::string> metric_names() const override {
    return {"Loss/Q", "Loss/pi", "Alpha", "Entropy", "SigmaBar"};
  }
  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    return {{"pi", &k_.pi().net().params()}, {"q1", &q1_.net().params()}, {"q2", &q2_.net().params()},
            {"q1_target", &q1_.target().params()}, {"q2_target", &q2_.target().params()}};
  }
  void persist(sim::StateIO& io) override {
    k_.persist(io);
    q1_.persist(io);
    q2_.persist(io);
    io.val("dsac.sigma_bar", sigma_bar_);
  }
  nn::Critic<S>& q1() { return q1_; }
  SacCommon<S>& common() { return k_; }
  const Vec<S>& y_mu() const { return ymu_; }
  const Vec<S>& y_z() const { return yz_; }

 private:
  SacCommon<S> k_;
  nn::Critic<S> q1_, q2_;
  double penalty_, clip_, b_, tau_b_;
  double sigma_bar_[2] = {1.0, 1.0};
  Vec<S> ymu_, yz_, next_logp_;
  Eigen::VectorXd cmu2_[2], csig2_[2];
  Mat<S> t1_, next_u_, eps_, eps_next_, zeta_;
};

}  // namespace fdpi::rl
