// OmniSafe's "gaussian_learning" actor (spec algorithms §2.3): μ(x) = MLP [obs, 64, 64, act]
// with tanh hidden layers and a linear output, and a state-independent log σ vector
// (initialised to 0). log π(u|x) = Σ_d log N(u_d; μ_d, σ_d). Evaluation action = μ.
#pragma once
#include <cmath>
#include <numbers>
#include <vector>

#include "rl/nn/mlp.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::rl::nn {

template <typename S>
class GaussianPolicy {
 public:
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  GaussianPolicy(int obs, int act, const std::vector<int>& hidden, sim::Rng& rng)
      : mu_(sizes(obs, act, hidden), Activation::Tanh), log_std_(act, S(0)), dlog_std_(act, S(0)) {
    mu_.init_kaiming_uniform(rng);
  }

  Mlp<S>& mean_net() { return mu_; }
  ParamVec<S>& log_std() { return log_std_; }
  ParamVec<S>& dlog_std() { return dlog_std_; }
  void persist(sim::StateIO& io) {
    mu_.persist(io);
    io.vec("policy.log_std", log_std_);
  }
  int act_dim() const { return int(log_std_.size()); }

  // μ for a batch (valid until the next forward)
  const Mat<S>& forward(const Eigen::Ref<const Mat<S>>& X) { return mu_.forward(X); }

  // log π(u|x) per row for the last forward's μ
  void log_prob(const Mat<S>& mu, const Mat<S>& U, Vec& out) const {
    const int n = int(U.rows()), a = act_dim();
    out.resize(n);
    const S half_log_2pi = S(0.5 * std::log(2 * std::numbers::pi));
    for (int i = 0; i < n; ++i) {
      S s = 0;
      for (int d = 0; d < a; ++d) {
        const S z = (U(i, d) - mu(i, d)) / std::exp(log_std_[d]);
        s += S(-0.5) * z * z - log_std_[d] - half_log_2pi;
      }
      out(i) = s;
    }
  }

  // given g_i = dL/d log π(u_i|x_i) for the last forward: adds dL/dθ (μ net and log σ)
  // ∂ log π/∂μ_d = (u_d − μ_d)/σ_d², ∂ log π/∂ log σ_d = ((u_d − μ_d)/σ_d)² − 1
  // extra_mu (optional, n × act) adds a direct dL/dμ (KL terms of FOCOPS and CUP)
  void backward_log_prob(const Mat<S>& mu, const Mat<S>& U, const Vec& g, const Mat<S>* extra_mu = nullptr) {
    const int n = int(U.rows()), a = act_dim();
    G_.resize(n, a);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < a; ++d) {
        const S sd = std::exp(log_std_[d]), z = (U(i, d) - mu(i, d)) / sd;
        G_(i, d) = g(i) * z / sd + (extra_mu ? (*extra_mu)(i, d) : S(0));
        dlog_std_[d] += g(i) * (z * z - S(1));
      }
    mu_.backward(G_);
  }

  // KL(π_θ ‖ π_ref) per row (summed over dims) for the last forward's μ, with, when wanted,
  // its gradients scaled by row weights w: dmu(i, d) += w_i ∂KL_i/∂μ_d = w_i (μ − μ_r)/σ_r²,
  // and dlog_std_ += Σ_i w_i ∂KL_i/∂log σ_d = Σ_i w_i (σ²/σ_r² − 1)
  void kl_to(const Mat<S>& mu, const Mat<S>& mu_ref, const ParamVec<S>& log_std_ref, Vec& kl) const {
    const int n = int(mu.rows()), a = act_dim();
    kl.resize(n);
    for (int i = 0; i < n; ++i) {
      double s = 0;
      for (int d = 0; d < a; ++d) {
        const double ln = log_std_[d], lr = log_std_ref[d], vn = std::exp(2 * ln), vr = std::exp(2 * lr);
        const double dm = double(mu(i, d)) - double(mu_ref(i, d));
        s += lr - ln + (vn + dm * dm) / (2 * vr) - 0.5;
      }
      kl(i) = S(s);
    }
  }
  void kl_to_grad(const Mat<S>& mu, const Mat<S>& mu_ref, const ParamVec<S>& log_std_ref, const Vec& w,
                  Mat<S>& dmu) {
    const int n = int(mu.rows()), a = act_dim();
    dmu.resize(n, a);
    for (int d = 0; d < a; ++d) {
      const double vr = std::exp(2 * double(log_std_ref[d])), vn = std::exp(2 * double(log_std_[d]));
      double gs = 0;
      for (int i = 0; i < n; ++i) {
        dmu(i, d) = S(double(w(i)) * (double(mu(i, d)) - double(mu_ref(i, d))) / vr);
        gs += double(w(i)) * (vn / vr - 1);
      }
      dlog_std_[d] += S(gs);
    }
  }

  // mean over rows of Σ_d KL(N(μ_o, σ_o) ‖ N(μ, σ)) for the last forward's μ
  S mean_kl_from(const Mat<S>& mu_old, const ParamVec<S>& log_std_old, const Mat<S>& mu) const {
    const int n = int(mu.rows()), a = act_dim();
    double s = 0;
    for (int d = 0; d < a; ++d) {
      const double lo = log_std_old[d], ln = log_std_[d];
      const double vo = std::exp(2 * lo), vn = std::exp(2 * ln);
      for (int i = 0; i < n; ++i) {
        const double dm = double(mu_old(i, d)) - double(mu(i, d));
        s += ln - lo + (vo + dm * dm) / (2 * vn) - 0.5;
      }
    }
    return S(s / n);
  }

  // Σ_d H(N(μ_d, σ_d)) (the same for every state)
  S entropy() const {
    double h = 0;
    for (S l : log_std_) h += 0.5 + 0.5 * std::log(2 * std::numbers::pi) + double(l);
    return S(h);
  }

  // exchange the backward workspace with a second one (learners alternating two batch sizes)
  void swap_workspace() { G_.swap(G_alt_); }

  void zero_grad() {
    mu_.zero_grad();
    std::fill(dlog_std_.begin(), dlog_std_.end(), S(0));
  }

 private:
  static std::vector<int> sizes(int obs, int act, const std::vector<int>& hidden) {
    std::vector<int> s{obs};
    s.insert(s.end(), hidden.begin(), hidden.end());
    s.push_back(act);
    return s;
  }
  Mlp<S> mu_;
  ParamVec<S> log_std_, dlog_std_;
  Mat<S> G_, G_alt_;
};

}  // namespace fdpi::rl::nn
