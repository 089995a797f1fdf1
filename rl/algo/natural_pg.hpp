// The OmniSafe second-order base (spec algorithms §2.5; OS base/natural_pg.py, trpo.py,
// utils/math.py) for CPO, RCPO and CRPO. On the full epoch batch at θ_old:
//   g = ∇θ mean_B[ρ·Â]                                   (ρ = 1 at θ_old)
//   Hv = ∇²θ mean_{B, dims} KL(π_old ‖ π_θ)·v + 0.1·v    (Fisher-vector product)
//   x ≈ H⁻¹g by 15 steps of conjugate gradient
//   Δθ = √(2δ / (xᵀHx + 1e-8))·x                          (natural-gradient step, δ = target_kl)
// and TRPO's backtracking line search (fractions 0.8^k). For the Gaussian actor the KL
// Hessian at θ_old is exactly the Gauss–Newton form: Jμᵀ diag(1/σ²) Jμ / (B·A) on the mean
// network and 2/A on each log σ, computed here with a Jacobian-vector product (Mlp::jvp)
// and one backward pass. The actor updates once per epoch, before the critics, which then
// train for update_iters passes of minibatches.
#pragma once
#include <cmath>
#include <string>
#include <vector>

#include "rl/algo/policy_gradient.hpp"

namespace fdpi::rl {

inline Settings natural_pg_settings() {
  Settings s = on_policy_settings();
  s.set("update_iters=10", "second-order defaults");
  s.set("batch=128", "second-order defaults");
  s.set("target_kl=0.01", "second-order defaults");
  s.set("critic_lr=0.001", "second-order defaults");
  s.def("cg_iters", 15, "conjugate-gradient iterations", integer(1, 10000))
      .def("cg_damping", 0.1, "damping added to the Fisher-vector product", real(0, 1e6))
      .def("line_search_steps", 15, "backtracking steps (fractions 0.8^k)", integer(1, 1000));
  return s;
}

// x ≈ A⁻¹ rhs for a symmetric positive-definite A given as a product v ↦ Av: conjugate
// gradient from x = 0, at most `iters` steps, stopping once ‖r‖ < 1e-10; 1e-6 is added to
// the denominators (OmniSafe's variant)
struct CgWork {
  Eigen::VectorXd r, p, z;  // residual, direction, A·direction (kept between calls)
};
template <typename Product>
void cg_solve(const Product& A, const Eigen::VectorXd& rhs, int iters, Eigen::VectorXd& x, CgWork& w) {
  x.setZero(rhs.size());
  Eigen::VectorXd &r = w.r, &p = w.p, &z = w.z;
  r = rhs;
  p = rhs;
  double rr = r.dot(r);
  for (int k = 0; k < iters; ++k) {
    A(p, z);
    const double alpha = rr / (p.dot(z) + 1e-6);
    x += alpha * p;
    r -= alpha * z;
    const double rr_new = r.dot(r);
    if (std::sqrt(rr_new) < 1e-10) break;
    p = r + (rr_new / (rr + 1e-6)) * p;
    rr = rr_new;
  }
}

template <typename S>
class NaturalPG : public PolicyGradient<S> {
 public:
  using Base = PolicyGradient<S>;
  using Vec = typename Base::Vec;
  using Mat = typename Base::Mat;
  using VecD = Eigen::VectorXd;

  NaturalPG(int obs, int act, const Settings& s, uint64_t seed, bool use_cost)
      : Base(obs, act, s, seed, use_cost), line_search_steps_(s.integer("line_search_steps")),
        cg_iters_(s.integer("cg_iters")), damping_(s["cg_damping"]) {}

  // the trust-region family has no actor optimiser: nothing to decay
  void end_epoch(int, int) override {}
  // unused by the second-order family (no first-order actor steps)
  double actor_loss(const Vec&, const Vec&, const Vec&, Vec&, double&) override { return 0; }

  void update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) override {
    this->before_update(mean_ep_cost, m);
    this->surrogate_advantage(b.adv_r, b.adv_c, this->adv_);
    prepare(b);
    actor_update(b, mean_ep_cost, m);
    // critics after the actor: update_iters passes of minibatches
    const int n = b.size(), mb = this->s_.integer("batch"), iters = this->s_.integer("update_iters");
    auto& idx = this->idx_;
    idx.resize(n);
    double lvr = 0, lvc = 0;
    int steps = 0;
    for (int it = 0; it < iters; ++it) {
      std::iota(idx.begin(), idx.end(), 0);
      for (int i = n - 1; i > 0; --i) std::swap(idx[i], idx[this->rng_.below(uint64_t(i) + 1)]);
      for (int st = 0; st < n; st += mb) {
        const int k = std::min(mb, n - st);
        this->gather(b, st, k);
        lvr += this->critic_step(this->vr_, this->vr_adam_, this->ret_r_mb_);
        if (this->use_cost_) lvc += this->critic_step(this->vc_, this->vc_adam_, this->ret_c_mb_);
        ++steps;
      }
    }
    m.put("Loss/Loss_reward_critic", lvr / steps);
    if (this->use_cost_) m.put("Loss/Loss_cost_critic", lvc / steps);
    m.put("Train/Entropy", double(this->pi_.entropy()));
    double sd = 0;
    for (S l : this->pi_.log_std()) sd += std::exp(double(l));
    m.put("Train/PolicyStd", sd / this->pi_.act_dim());
  }

  // ---- the pieces, public for the tests ----

  // record θ_old and π_old on the batch
  void prepare(const RolloutBatch<S>& b) {
    get_flat(theta_old_);
    this->mu_old_ = this->pi_.forward(b.x);
    this->log_std_old_ = this->pi_.log_std();
  }

  int num_params() { return int(this->pi_.mean_net().num_params() + this->pi_.log_std().size()); }
  void get_flat(VecD& th) {
    auto& p = this->pi_.mean_net().params();
    auto& l = this->pi_.log_std();
    th.resize(Eigen::Index(p.size() + l.size()));
    for (size_t i = 0; i < p.size(); ++i) th(Eigen::Index(i)) = double(p[i]);
    for (size_t i = 0; i < l.size(); ++i) th(Eigen::Index(p.size() + i)) = double(l[i]);
  }
  void set_flat(const VecD& th) {
    auto& p = this->pi_.mean_net().params();
    auto& l = this->pi_.log_std();
    for (size_t i = 0; i < p.size(); ++i) p[i] = S(th(Eigen::Index(i)));
    for (size_t i = 0; i < l.size(); ++i) l[i] = S(th(Eigen::Index(p.size() + i)));
  }
  const VecD& theta_old() const { return theta_old_; }

  // mean_B[ρ·adv] at the current θ and, when g is given, its gradient
  double surrogate(const RolloutBatch<S>& b, const Vec& adv, VecD* g = nullptr) {
    const Mat& mu = this->pi_.forward(b.x);
    this->pi_.log_prob(mu, b.u, lp_);
    const int n = b.size();
    double v = 0;
    w_.resize(n);
    for (int i = 0; i < n; ++i) {
      const double rho = std::exp(double(lp_(i)) - double(b.logp(i)));
      v += rho * double(adv(i)) / n;
      w_(i) = S(rho * double(adv(i)) / n);  // ∂/∂log π_i
    }
    if (g) {
      this->pi_.zero_grad();
      this->pi_.backward_log_prob(mu, b.u, w_);
      flat_grads(*g);
    }
    return v;
  }

  // mean over batch and action dims of KL(π_old ‖ π_θ) at the current θ
  double mean_kl(const RolloutBatch<S>& b) {
    const Mat& mu = this->pi_.forward(b.x);
    return double(this->pi_.mean_kl_from(this->mu_old_, this->log_std_old_, mu)) / this->pi_.act_dim();
  }

  // Hv + damping·v at θ_old (the batch must have been prepared; θ at θ_old)
  void fvp(const RolloutBatch<S>& b, const VecD& v, VecD& out) {
    auto& net = this->pi_.mean_net();
    const size_t np = net.num_params();
    const int a = this->pi_.act_dim(), n = b.size();
    tangent_.resize(np);
    for (size_t i = 0; i < np; ++i) tangent_[i] = S(v(Eigen::Index(i)));
    this->pi_.forward(b.x);
    net.jvp(tangent_.data(), jv_);  // Jμ v, n × a
    for (int d = 0; d < a; ++d) {
      const S inv_var = S(std::exp(-2.0 * double(this->pi_.log_std()[d])) / (double(n) * a));
      jv_.col(d) *= inv_var;
    }
    net.zero_grad();
    net.backward(jv_);
    out.resize(v.size());
    const auto& g = net.grads();
    const double damp = damping_;
    for (size_t i = 0; i < np; ++i) out(Eigen::Index(i)) = double(g[i]) + damp * v(Eigen::Index(i));
    for (int d = 0; d < a; ++d) {
      const Eigen::Index k = Eigen::Index(np + d);
      out(k) = 2.0 / a * v(k) + damp * v(k);
    }
  }

  // x ≈ H⁻¹ rhs: conjugate gradient from x = 0, cg_iters steps, residual tolerance 1e-10,
  // 1e-6 added to the denominators (OmniSafe's variant)
  void conjugate_gradient(const RolloutBatch<S>& b, const VecD& rhs, VecD& x) {
    cg_solve([&](const VecD& v, VecD& out) { fvp(b, v, out); }, rhs, cg_iters_, x, cg_);
  }

 protected:
  // the algorithm's actor step (θ is at θ_old on entry)
  virtual void actor_update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) = 0;

  // TRPO: natural-gradient direction on the surrogate advantage, then the line search
  // accepting the first 0.8^k step whose surrogate improved and whose mean KL ≤ δ
  void trpo_step(const RolloutBatch<S>& b, const Vec& adv, Metrics& m) {
    VecD &g = g_, &x = x_, &hx = hx_, &dir = dir_;
    const double before = surrogate(b, adv, &g);
    conjugate_gradient(b, g, x);
    fvp(b, x, hx);
    const double xhx = x.dot(hx), delta = this->s_["target_kl"];
    const double alpha = std::sqrt(2 * delta / (xhx + 1e-8));
    dir = alpha * x;
    if (!dir.allFinite()) throw NonFinite("the natural-gradient step direction is not finite");
    double frac = 1.0, kl = 0;
    int accepted = 0;
    for (int k = 0; k < line_search_steps_; ++k) {
      theta_try_ = theta_old_ + frac * dir;
      set_flat(theta_try_);
      const double now = surrogate(b, adv);
      kl = mean_kl(b);
      if (std::isfinite(now) && now - before >= 0 && kl <= delta) {
        accepted = k + 1;
        break;
      }
      frac *= 0.8;
    }
    if (!accepted) set_flat(theta_old_);  // no acceptable step: the update is zero
    m.put("Misc/AcceptanceStep", accepted);
    m.put("Misc/Alpha", alpha * (accepted ? frac : 0));
    m.put("Misc/FinalStepNorm", accepted ? (frac * dir).norm() : 0.0);
    m.put("Misc/xHx", xhx);
    m.put("Misc/gradient_norm", g.norm());
    m.put("Loss/Loss_pi", -surrogate(b, adv));
    m.put("Train/KL", accepted ? kl : 0.0);
  }

  void flat_grads(VecD& g) {
    auto& gp = this->pi_.mean_net().grads();
    auto& gs = this->pi_.dlog_std();
    g.resize(Eigen::Index(gp.size() + gs.size()));
    for (size_t i = 0; i < gp.size(); ++i) g(Eigen::Index(i)) = double(gp[i]);
    for (size_t i = 0; i < gs.size(); ++i) g(Eigen::Index(gp.size() + i)) = double(gs[i]);
  }

  int line_search_steps_, cg_iters_;
  double damping_;
  CgWork cg_;
  VecD g_, bc_, x_, p_, hx_, dir_, theta_try_;  // the update's vectors, kept allocated
  VecD theta_old_;
  Vec lp_, w_;
  Mat jv_;
  nn::ParamVec<S> tangent_;
};

}  // namespace fdpi::rl
