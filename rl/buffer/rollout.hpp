// On-policy rollout buffer (spec algorithms §2.1–§2.2): one epoch of (x, u, r, c, V_r, V_c,
// log π) with GAE for reward and cost closed per path, then the epoch's advantage
// normalisation: A^R standardised, A^C only centred. Storage is allocated once.
#pragma once
#include <cmath>
#include <stdexcept>
#include <vector>

#include "rl/nn/mlp.hpp"

namespace fdpi::rl {

template <typename S>
struct RolloutBatch {
  nn::Mat<S> x, u;                              // steps × obs (normalised), steps × act
  Eigen::Matrix<S, Eigen::Dynamic, 1> logp;     // log π_old(u|x)
  Eigen::Matrix<S, Eigen::Dynamic, 1> adv_r;    // standardised reward advantages
  Eigen::Matrix<S, Eigen::Dynamic, 1> adv_c;    // centred cost advantages
  Eigen::Matrix<S, Eigen::Dynamic, 1> ret_r;    // value targets A + V
  Eigen::Matrix<S, Eigen::Dynamic, 1> ret_c;
  int size() const { return int(x.rows()); }
};

class RolloutBuffer {
 public:
  RolloutBuffer(int steps, int obs_dim, int act_dim, double gamma, double lam, double lam_c)
      : n_(steps), obs_(obs_dim), act_(act_dim), gamma_(gamma), lam_(lam), lam_c_(lam_c),
        x_(size_t(steps) * obs_dim), u_(size_t(steps) * act_dim), r_(steps), c_(steps), vr_(steps), vc_(steps),
        logp_(steps), adv_r_(steps), adv_c_(steps), ret_r_(steps), ret_c_(steps) {}

  int capacity() const { return n_; }
  int size() const { return ptr_; }

  void store(const float* x, const float* u, double r, double c, double vr, double vc, double logp) {
    if (ptr_ >= n_) throw std::logic_error("RolloutBuffer: full");
    std::copy(x, x + obs_, x_.begin() + size_t(ptr_) * obs_);
    std::copy(u, u + act_, u_.begin() + size_t(ptr_) * act_);
    r_[ptr_] = r, c_[ptr_] = c, vr_[ptr_] = vr, vc_[ptr_] = vc, logp_[ptr_] = logp;
    ++ptr_;
  }

  // close the current path with bootstrap values V_T (0 when terminated, V(final obs) on a
  // time-out, V(next obs) at the epoch's end): δ_t = r_t + γV_{t+1} − V_t,
  // A_t = Σ_k (γλ)^k δ_{t+k}, target_t = A_t + V_t; the cost uses the reward γ (§2.2)
  void finish_path(double last_vr, double last_vc) {
    double ar = 0, ac = 0;
    for (int t = ptr_ - 1; t >= start_; --t) {
      const double nvr = t + 1 < ptr_ ? vr_[t + 1] : last_vr, nvc = t + 1 < ptr_ ? vc_[t + 1] : last_vc;
      const double dr = r_[t] + gamma_ * nvr - vr_[t], dc = c_[t] + gamma_ * nvc - vc_[t];
      ar = dr + gamma_ * lam_ * ar;
      ac = dc + gamma_ * lam_c_ * ac;
      adv_r_[t] = ar, adv_c_[t] = ac;
      ret_r_[t] = ar + vr_[t], ret_c_[t] = ac + vc_[t];
    }
    start_ = ptr_;
  }

  // the epoch's batch; A^R ← (A^R − mean)/(std + 1e-8), A^C ← A^C − mean; then empty
  template <typename S>
  void get(RolloutBatch<S>& b) {
    if (start_ != ptr_) throw std::logic_error("RolloutBuffer: a path is still open");
    const int n = ptr_;
    b.x.resize(n, obs_);
    b.u.resize(n, act_);
    b.logp.resize(n), b.adv_r.resize(n), b.adv_c.resize(n), b.ret_r.resize(n), b.ret_c.resize(n);
    double mr = 0, mc = 0;
    for (int t = 0; t < n; ++t) mr += adv_r_[t], mc += adv_c_[t];
    mr /= n, mc /= n;
    double vr = 0;
    for (int t = 0; t < n; ++t) vr += (adv_r_[t] - mr) * (adv_r_[t] - mr);
    const double sr = std::sqrt(vr / n);  // population std, as torch.std_mean(unbiased=False)
    for (int t = 0; t < n; ++t) {
      for (int j = 0; j < obs_; ++j) b.x(t, j) = S(x_[size_t(t) * obs_ + j]);
      for (int j = 0; j < act_; ++j) b.u(t, j) = S(u_[size_t(t) * act_ + j]);
      b.logp(t) = S(logp_[t]);
      b.adv_r(t) = S((adv_r_[t] - mr) / (sr + 1e-8));
      b.adv_c(t) = S(adv_c_[t] - mc);
      b.ret_r(t) = S(ret_r_[t]);
      b.ret_c(t) = S(ret_c_[t]);
    }
    ptr_ = start_ = 0;
  }

  // raw (un-normalised) advantages and targets of step t, for tests
  double adv_r(int t) const { return adv_r_[t]; }
  double adv_c(int t) const { return adv_c_[t]; }
  double ret_r(int t) const { return ret_r_[t]; }

 private:
  int n_, obs_, act_;
  double gamma_, lam_, lam_c_;
  int ptr_ = 0, start_ = 0;
  std::vector<float> x_, u_;
  std::vector<double> r_, c_, vr_, vc_, logp_, adv_r_, adv_c_, ret_r_, ret_c_;
};

}  // namespace fdpi::rl
