// CPO (spec algorithms §5; OmniSafe second_order/cpo.py). Per epoch on the full batch:
//   g = ∇ mean ρA^R,  b = ∇ mean ρA^C,  x = H⁻¹g,  p = H⁻¹b  (15-step CG each)
//   q = xᵀHx,  r = gᵀp,  s = bᵀp,  c = Ĵ_C − d  (undiscounted epoch mean episode cost)
// case 4: bᵀb ≤ 1e-6 and c < 0 → TRPO; else A = q − r²/s, B = 2δ − c²/s and
//   case 3 (c < 0, B < 0): the whole trust region is feasible → TRPO step
//   case 2 (c < 0 ≤ B) and case 1 (c ≥ 0, B ≥ 0): the dual solution (λ*, ν*),
//       Δ = (x − ν* p)/λ*
//   case 0 (c ≥ 0, B < 0): infeasible recovery, Δ = −√(2δ/s)·p
// then a 20-step line search (0.8^k): accept when (cases 2–4 only) the reward surrogate
// did not get worse, the cost surrogate rose by at most max(−c, 0), and mean KL ≤ δ.
// With the paper's d = 0, c ≥ 0 always: CPO runs only the recovery cases 0 and 1.
#pragma once
#include <algorithm>
#include <limits>

#include "rl/algo/natural_pg.hpp"

namespace fdpi::rl {

inline Settings cpo_settings() {
  Settings s = natural_pg_settings();
  s.set("line_search_steps=20", "cpo");
  return s;
}

// the CPO step from the CG solutions (x = H⁻¹g, p = H⁻¹b) and the scalars of §5:
// Δ = coef_x·x + coef_p·p
struct CpoStep {
  int optim_case = 0;
  double lambda = 0, nu = 0;   // λ*, ν*
  double coef_x = 0, coef_p = 0;
};

inline CpoStep cpo_step(double q, double r, double s, double c, double bb, double delta) {
  CpoStep st;
  const double eps = 1e-8;
  if (bb <= 1e-6 && c < 0) {
    st.optim_case = 4;
  } else {
    const double A = q - r * r / (s + eps), B = 2 * delta - c * c / (s + eps);
    if (c < 0 && B < 0) st.optim_case = 3;
    else if (c < 0 && B >= 0) st.optim_case = 2;
    else if (c >= 0 && B >= 0) st.optim_case = 1;
    else st.optim_case = 0;
    if (st.optim_case == 1 || st.optim_case == 2) {
      const double la = std::sqrt(A / B), lb = std::sqrt(q / (2 * delta)), ct = c + eps;
      const double inf = std::numeric_limits<double>::infinity();
      double la_s, lb_s;
      // torch.clamp semantics: min(max(v, lo), hi), so hi wins when lo > hi
      auto tclamp = [](double v, double lo, double hi) { return std::min(std::max(v, lo), hi); };
      if (c < 0) {
        la_s = tclamp(la, 0.0, r / ct);
        lb_s = tclamp(lb, r / ct, inf);
      } else {
        la_s = tclamp(la, r / ct, inf);
        lb_s = tclamp(lb, 0.0, r / ct);
      }
      const double fa = -0.5 * (A / (la_s + eps) + B * la_s) - r * c / (s + eps);
      const double fb = -0.5 * (q / (lb_s + eps) + 2 * delta * lb_s);
      st.lambda = fa >= fb ? la_s : lb_s;
      st.nu = std::max(0.0, st.lambda * c - r) / (s + eps);
      st.coef_x = 1 / (st.lambda + eps);
      st.coef_p = -st.nu / (st.lambda + eps);
      return st;
    }
  }
  if (st.optim_case >= 3) {
    const double f = std::sqrt(2 * delta / (q + eps));
    st.lambda = 1 / f;
    st.coef_x = f;
  } else {  // case 0
    st.coef_p = -std::sqrt(2 * delta / (s + eps));
  }
  return st;
}

template <typename S>
class Cpo : public NaturalPG<S> {
 public:
  using Base = NaturalPG<S>;
  using Vec = typename Base::Vec;
  using VecD = typename Base::VecD;
  Cpo(int obs, int act, const Settings& s, uint64_t seed) : Base(obs, act, s, seed, true) {}

  std::vector<std::string> metric_names() const override {
    return {"Loss/Loss_pi", "Loss/Loss_cost", "Loss/Loss_reward_critic", "Loss/Loss_cost_critic", "Train/KL",
            "Train/Entropy", "Train/PolicyStd", "Misc/cost_gradient_norm", "Misc/A", "Misc/B", "Misc/q", "Misc/r",
            "Misc/s", "Misc/Lambda_star", "Misc/Nu_star", "Misc/OptimCase", "Misc/AcceptanceStep",
            "Misc/FinalStepNorm"};
  }

 protected:
  void actor_update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) override {
    epoch_cost(mean_ep_cost);
    const double delta = this->s_["target_kl"], c = mean_ep_cost - this->s_["cost_limit"];
    VecD &g = this->g_, &bc = this->bc_, &x = this->x_, &p = this->p_, &hx = this->hx_, &dir = this->dir_;
    const double rew_before = this->surrogate(b, b.adv_r, &g);
    const double cost_before = this->surrogate(b, b.adv_c, &bc);
    this->conjugate_gradient(b, g, x);
    this->fvp(b, x, hx);
    const double q = x.dot(hx);
    this->conjugate_gradient(b, bc, p);
    const double r = g.dot(p), s = bc.dot(p);
    const CpoStep st = cpo_step(q, r, s, c, bc.dot(bc), delta);
    dir = st.coef_x * x + st.coef_p * p;
    if (!dir.allFinite()) throw NonFinite("CPO's step direction is not finite (case " + std::to_string(st.optim_case) + ")");
    double frac = 1.0, kl = 0;
    int accepted = 0;
    for (int k = 0; k < this->line_search_steps_; ++k) {
      this->theta_try_ = this->theta_old_ + frac * dir;
      this->set_flat(this->theta_try_);
      const double rew = this->surrogate(b, b.adv_r), cost = this->surrogate(b, b.adv_c);
      kl = this->mean_kl(b);
      if (!std::isfinite(kl)) continue;  // OmniSafe's quirk: no shrink on a non-finite KL
      const bool reward_ok = st.optim_case > 1 ? rew - rew_before >= 0 : true;
      if (reward_ok && cost - cost_before <= std::max(-c, 0.0) && kl <= delta) {
        accepted = k + 1;
        break;
      }
      frac *= 0.8;
    }
    if (!accepted) this->set_flat(this->theta_old_);  // logged as AcceptanceStep 0
    const double A = q - r * r / (s + 1e-8), B = 2 * delta - c * c / (s + 1e-8);
    m.put("Loss/Loss_pi", -this->surrogate(b, b.adv_r));
    m.put("Loss/Loss_cost", this->surrogate(b, b.adv_c));
    m.put("Train/KL", accepted ? kl : 0.0);
    m.put("Misc/cost_gradient_norm", bc.norm());
    m.put("Misc/A", A);
    m.put("Misc/B", B);
    m.put("Misc/q", q);
    m.put("Misc/r", r);
    m.put("Misc/s", s);
    m.put("Misc/Lambda_star", st.lambda);
    m.put("Misc/Nu_star", st.nu);
    m.put("Misc/OptimCase", st.optim_case);
    m.put("Misc/AcceptanceStep", accepted);
    m.put("Misc/FinalStepNorm", accepted ? (frac * dir).norm() : 0.0);
  }
};

}  // namespace fdpi::rl
