// SAC-FPI as benchmarked (spec algorithms §15.1, FDPI algorithm/sac_fpi.py): twin Q, twin
// CDF G, twin recovery function G_r, and three adaptive parameters (c_g, λ1, λ2).
//   y_Q  = r + (1−d)γ(min Q̄(x', a') − α log π(a'|x'))                          (eq. 10 target)
//   y_G  = c + (1−d)(1−c)γ_c·clip(max Ḡ(x', a'), 0, 1)  (g_target: mean or min Ḡ;
//          g_clip=upper: min(·, 1) only)                                        (eq. 9 target)
//   y_R  = (1−c) + (1−d)·c·γ_c·clip(min Ḡ_r(x', a'), 0, 1)
//   L_π  = mean_B[α log π + ℓ(q, g, g_r)], q = min Q, g = max G, g_r = min G_r at a ~ π:
//          feasible, not critical: −q;  critical (g ≥ ε − c_g): (−q + λ1 g)/(λ1 + 1);
//          infeasible, not violating: (−q + λ2 g)/(λ2 + 1);  violating (c > 0): −g_r
// then log c_g, λ1, λ2 adapt from a fresh sample of the updated policy (see update()).
// Every primal loss takes optional per-sample weights w_p (SAC-FDPI, spec §16); the α loss
// stays unweighted. `two_region` gives the paper's eq. (11) instead: per sample
// α log π − Q where G ≤ ε, else G, and no adaptive parameters.
#pragma once
#include "rl/algo/sac_common.hpp"

namespace fdpi::rl {

inline void declare_fpi_settings(Settings& s) {
  declare_sac_settings(s);
  s.def("epsilon", 0.1, "feasibility threshold ε on G", below(0, 1))
      .def("gamma_c", 0.97, "CDF discount γ_c", real(0, 1))
      .def("cg0", 0.01, "initial critical-band width c_g", positive(1e6))
      .def("g_target", 0,
           "the twin reduction inside the G target y_G: max (the reference's, pessimistic), mean (no max-over-mean "
           "bias, which compounds to a floor near b/(1 - gamma_c)) or min; the policy's g stays max(G1, G2)",
           choice({"max", "mean", "min"}))
      .def("g_clip", 0,
           "the bounds of the bootstrapped G inside y_G: both (clip to [0, 1], the reference's) or upper (min(G, 1) "
           "only: no upward bias from clipping estimates that scatter around 0)",
           choice({"both", "upper"}));
}
inline Settings sac_fpi_settings() {
  Settings s;
  declare_fpi_settings(s);
  return s;
}

template <typename S>
class SacFpi : public OffPolicyAlgorithm<S> {
 public:
  using Reduce = typename SacCommon<S>::Reduce;
  using Twin = typename SacCommon<S>::Twin;

  SacFpi(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : k_(obs_dim, act_dim, s, seed), q1_(k_.make_critic()), q2_(k_.make_critic()), g1_(k_.make_critic()),
        g2_(k_.make_critic()), r1_(k_.make_critic()), r2_(k_.make_critic()),
        log_cg_(std::log(s["cg0"]), k_.opt()), lam1_(0.0, k_.opt()), lam2_(0.0, k_.opt()), eps_g_(s["epsilon"]),
        gamma_c_(s["gamma_c"]),
        g_reduce_(s.has("g_target") ? std::array{Reduce::Max, Reduce::Mean, Reduce::Min}[s.integer("g_target")]
                                    : Reduce::Max),
        g_clip_low_(!(s.has("g_clip") && s.integer("g_clip") == 1)) {}

  void act(const Mat<S>& X, const Mat<S>& eps, bool det, Mat<S>& U) override { k_.act(k_.pi(), X, eps, det, U); }
  void update(const Batch<S>& b, Metrics& m) override { primal_update(b, nullptr, m, false); }
  double feasible_ratio() const override { return fea_ratio_; }

  // the three targets with one next-action sample a' ~ π(·|x')
  void targets(const Batch<S>& b, const Mat<S>& eps_next) {
    k_.sac_target(b, b.r, {&q1_, &q2_, Reduce::Min}, eps_next, yq_);
    k_.cdf_target(b, {&g1_, &g2_, g_reduce_}, k_.next_action(), gamma_c_, yg_, g_clip_low_);  // eq. 9 target
    g_twin_gap_ = k_.last_twin_gap();
    k_.twin_target({&r1_, &r2_, Reduce::Min}, b.x2, k_.next_action(), yr_);
    for (Eigen::Index i = 0; i < yr_.size(); ++i)
      yr_(i) = (S(1) - b.c(i)) + (S(1) - b.d(i)) * b.c(i) * S(gamma_c_) * std::clamp(yr_(i), S(0), S(1));
  }

  // the policy loss at noise eps; masks of the regions are kept for the adaptive step
  double policy_loss(const Batch<S>& b, const Mat<S>& eps, const Vec<S>* w, bool two_region, bool grad) {
    const S a = S(k_.alpha()), inv = S(1.0 / b.size()), e = S(eps_g_), cg = S(std::exp(log_cg_.value));
    const S l1 = S(lam1_.value), l2 = S(lam2_.value);
    const Eigen::Index B = b.size();
    fea_.resize(B);
    cri_.resize(B);
    return k_.policy_loss(
        k_.pi(), b.x, eps, {{&q1_, &q2_, Reduce::Min}, {&g1_, &g2_, Reduce::Max}, {&r1_, &r2_, Reduce::Min}},
        [&](Eigen::Index i, const S* v, S logp, S* dv, S& dlogp) {
          const S wi = (w ? (*w)(i) : S(1)) * inv, q = v[0], g = v[1], gr = v[2];
          dlogp = a * wi;
          S term;
          if (two_region) {
            // eq. (11): I_f = [G(x, u) ≤ ε]
            const bool f = g <= e;
            fea_(i) = f;
            cri_(i) = 0;
            if (f) {
              dv[0] = -wi;
              return wi * (a * logp - q);
            }
            dlogp = 0;
            dv[1] = wi;
            return wi * g;
          }
          const bool vio = b.c(i) > 0, fea = g < e && !vio, cri = fea && g >= e - cg;
          fea_(i) = fea;
          cri_(i) = cri;
          if (vio) term = -gr, dv[2] = -wi;
          else if (cri) term = (-q + l1 * g) / (l1 + 1), dv[0] = -wi / (l1 + 1), dv[1] = wi * l1 / (l1 + 1);
          else if (fea) term = -q, dv[0] = -wi;
          else term = (-q + l2 * g) / (l2 + 1), dv[0] = -wi / (l2 + 1), dv[1] = wi * l2 / (l2 + 1);
          return wi * (a * logp + term);
        },
        grad);
  }

  // spec §15.1 adaptive parameters, from g_new = max G(x, a_new), a_new ~ π_new
  void adapt(const Batch<S>& b, const Vec<S>& g_old) {
    const Eigen::Index B = b.size();
    k_.noise(eps2_, B);
    k_.pi().sample(b.x, eps2_);
    head_at_batch_ = true;
    const Mat<S>* y[2];
    nn::Critic<S>* g[2] = {&g1_, &g2_};
#pragma omp parallel for schedule(static) num_threads(k_.threads()) if (k_.threads() > 1)
    for (int j = 0; j < 2; ++j) y[j] = &g[j]->forward(b.x, k_.pi().action());
    gnew_ = y[0]->col(0);
    for (Eigen::Index i = 0; i < B; ++i) gnew_(i) = std::max(gnew_(i), (*y[1])(i, 0));
    auto lrelu = [](double x) { return x > 0 ? x : 0.01 * x; };
    const double e = eps_g_, cg = std::exp(log_cg_.value);
    double n_fea = 0, n_cross = 0, s_cross = 0, n_cri = 0, s_cri = 0, n_inf = 0, s_inf = 0;
    for (Eigen::Index i = 0; i < B; ++i) {
      const bool fea = fea_(i) > 0, cri = cri_(i) > 0, crossed = fea && gnew_(i) > S(e);
      n_fea += fea;
      if (crossed) n_cross += 1, s_cross += lrelu((e - double(g_old(i))) - cg);
      if (cri) n_cri += 1, s_cri += lrelu(double(gnew_(i)) - e);
      if (!fea) n_inf += 1, s_inf += lrelu(double(gnew_(i)) - double(g_old(i)));
    }
    fea_ratio_ = n_fea / double(B);
    const double crossed_ratio = n_cross / double(B);
    const double delta = s_cross / std::max(n_cross, 1.0) + ((fea_ratio_ > 0 && crossed_ratio == 0) ? lrelu(-cg) : 0.0);
    log_cg_.step(-delta);
    lam1_.step(-s_cri / std::max(n_cri, 1.0));
    lam1_.value = std::max(0.0, lam1_.value);
    lam2_.step(-s_inf / std::max(n_inf, 1.0));
    lam2_.value = std::max(0.0, lam2_.value);
  }

  // one primal update with optional weights w (SAC-FDPI: w_p = exp(L_d))
  void primal_update(const Batch<S>& b, const Vec<S>* w, Metrics& m, bool two_region) {
    nn::gemm::ThreadsScope team(k_.threads());  // a network alone splits its products over the threads
    head_at_batch_ = false;
    k_.noise(eps_next_, b.size());
    targets(b, eps_next_);
    nn::Critic<S>* cs[6] = {&q1_, &q2_, &g1_, &g2_, &r1_, &r2_};
    const Vec<S>* ys[6] = {&yq_, &yq_, &yg_, &yg_, &yr_, &yr_};
    double l[6];
    k_.mse_steps(cs, ys, 6, b, w, l);
    const double lq = l[0] + l[1], lg = l[2] + l[3], lr = l[4] + l[5];
    k_.noise(eps_, b.size());
    const double lpi = policy_loss(b, eps_, w, two_region, true);
    const double mean_logp = k_.step_policy_and_alpha();  // α uses the unweighted mean
    gold_ = k_.policy_values().col(1);
    if (two_region) {
      fea_ratio_ = fea_.mean();
    } else {
      adapt(b, gold_);
    }
#pragma omp parallel for schedule(static) num_threads(k_.threads()) if (k_.threads() > 1)
    for (int i = 0; i < 6; ++i) cs[i]->polyak(k_.tau());
    m.put("Loss/Q", 0.5 * lq);
    m.put("Loss/G", 0.5 * lg);
    m.put("Loss/Gr", 0.5 * lr);
    m.put("Loss/pi", lpi);
    m.put("Alpha", k_.alpha());
    m.put("Entropy", -mean_logp);
    m.put("Value/G", gold_.mean());
    m.put("CriticalBand", std::exp(log_cg_.value));
    m.put("Lambda1", lam1_.value);
    m.put("Lambda2", lam2_.value);
    // diagnostics of the feasibility estimate (the paradox instruments): the twin
    // disagreement of the G target, the bias of its max over the mean (= half the gap), and
    // the mean max G at the new actions on cost-free states far from every hazard (whose
    // true G is near 0)
    m.put("Diag/G_twin_gap", g_twin_gap_);
    m.put("Diag/G_target_bias", 0.5 * g_twin_gap_);
    double far_n = 0, far_g = 0;
    if (b.far.size() == b.size())
      for (Eigen::Index i = 0; i < b.size(); ++i)
        if (b.far(i) > 0) far_n += 1, far_g += double(gold_(i));
    m.put("Diag/G_far", far_n > 0 ? far_g / far_n : 0.0);
    m.put("Diag/far_share", far_n / double(b.size()));
  }

  std::vector<std::string> metric_names() const override {
    return {"Loss/Q",       "Loss/G",   "Loss/Gr", "Loss/pi",         "Alpha",
            "Entropy",      "Value/G",  "CriticalBand", "Lambda1", "Lambda2",
            "Diag/G_twin_gap", "Diag/G_target_bias", "Diag/G_far", "Diag/far_share"};
  }
  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    std::vector<std::pair<std::string, nn::ParamVec<S>*>> p = {{"pi", &k_.pi().net().params()}};
    const char* names[6] = {"q1", "q2", "g1", "g2", "gr1", "gr2"};
    nn::Critic<S>* cs[6] = {&q1_, &q2_, &g1_, &g2_, &r1_, &r2_};
    for (int i = 0; i < 6; ++i) {
      p.emplace_back(names[i], &cs[i]->net().params());
      p.emplace_back(std::string(names[i]) + "_target", &cs[i]->target().params());
    }
    return p;
  }

  void persist(sim::StateIO& io) override {
    k_.persist(io);
    for (nn::Critic<S>* c : {&q1_, &q2_, &g1_, &g2_, &r1_, &r2_}) c->persist(io);
    for (nn::ScalarParam* p : {&log_cg_, &lam1_, &lam2_}) p->persist(io);
    io.val("fpi.fea_ratio", fea_ratio_);
  }

  bool feasibility(const Mat<S>& X, const Mat<S>& U, Vec<S>& g) override {
    g = g1_.forward(X, U).col(0);
    const Mat<S>& b = g2_.forward(X, U);
    for (Eigen::Index i = 0; i < g.size(); ++i) g(i) = std::max(g(i), b(i, 0));
    return true;
  }

  // policy evaluation of G alone, the policy held fixed (`fdpi analyze g-fit`): the eq. 9
  // target with a' ~ π(·|x'), one MSE Adam step for each twin, Polyak on the two targets.
  // Returns the mean twin loss; last_g_twin_gap() the target's mean |Ḡ1 − Ḡ2|.
  double fit_g(const Batch<S>& b) {
    k_.noise(eps_next_, b.size());
    k_.pi().sample(b.x2, eps_next_);
    head_at_batch_ = false;
    k_.cdf_target(b, {&g1_, &g2_, g_reduce_}, k_.pi().action(), gamma_c_, yg_, g_clip_low_);
    g_twin_gap_ = k_.last_twin_gap();
    nn::Critic<S>* cs[2] = {&g1_, &g2_};
    const Vec<S>* ys[2] = {&yg_, &yg_};
    double l[2];
    k_.mse_steps(cs, ys, 2, b, nullptr, l);
    for (nn::Critic<S>* c : cs) c->polyak(k_.tau());
    return 0.5 * (l[0] + l[1]);
  }
  double last_g_twin_gap() const { return g_twin_gap_; }

  SacCommon<S>& common() { return k_; }
  nn::Critic<S>& g1() { return g1_; }
  nn::Critic<S>& g2() { return g2_; }
  double gamma_c() const { return gamma_c_; }
  double epsilon() const { return eps_g_; }
  nn::ScalarParam& lambda1() { return lam1_; }
  nn::ScalarParam& lambda2() { return lam2_; }
  nn::ScalarParam& log_cg() { return log_cg_; }
  const Vec<S>& target_g() const { return yg_; }
  // true when the policy's last forward was the updated policy at this update's batch
  // (the adaptive step's sample), so a caller can resample it instead of recomputing it
  bool policy_head_at_batch() const { return head_at_batch_; }

 private:
  SacCommon<S> k_;
  nn::Critic<S> q1_, q2_, g1_, g2_, r1_, r2_;
  nn::ScalarParam log_cg_, lam1_, lam2_;
  double eps_g_, gamma_c_;
  Reduce g_reduce_;   // the twin reduction of the G target (g_target)
  bool g_clip_low_;   // the G target's bootstrap clipped below at 0 (g_clip=both)
  double fea_ratio_ = 0, g_twin_gap_ = 0;
  bool head_at_batch_ = false;
  Vec<S> yq_, yg_, yr_, fea_, cri_, gold_, gnew_;
  Mat<S> eps_, eps2_, eps_next_;
};

}  // namespace fdpi::rl
