// Tanh-squashed diagonal Gaussian policy (spec algorithms §11):
//   (μ, log σ) = MLP(x), log σ clipped to [−20, 2]; z = μ + σ·ε; u = tanh z;
//   log π(u|x) = Σ_j [log N(z_j; μ_j, σ_j) − 2(log 2 − z_j − softplus(−2 z_j))]
// The last term is the numerically stable form of log(1 − tanh² z). sample() keeps what
// backward() needs; backward() takes dL/du and dL/dlog π and accumulates dL/dθ.
#pragma once
#include <cmath>
#include <numbers>

#include "rl/nn/mlp.hpp"

namespace fdpi::rl::nn {

template <typename S>
inline S softplus(S x) {
  return x > S(20) ? x : std::log1p(std::exp(x));
}
template <typename S>
inline S sigmoid(S x) {
  return S(1) / (S(1) + std::exp(-x));
}

template <typename S>
class SquashedGaussianPolicy {
 public:
  static constexpr double kLogStdMin = -20.0, kLogStdMax = 2.0;

  SquashedGaussianPolicy(int obs_dim, int act_dim, const std::vector<int>& hidden)
      : act_dim_(act_dim), net_(sizes(obs_dim, act_dim, hidden)) {}

  Mlp<S>& net() { return net_; }
  void persist(sim::StateIO& io) { net_.persist(io); }
  int act_dim() const { return act_dim_; }

  // head of the last forward: means and clipped log-stds (batch × act_dim)
  const Mat<S>& mean() const { return mu_; }
  const Mat<S>& log_std() const { return ls_; }

  // μ and log σ for a batch of observations
  void head(const Eigen::Ref<const Mat<S>>& X) {
    const Mat<S>& out = net_.forward(X);
    const Eigen::Index B = X.rows();
    mu_.resize(B, act_dim_);
    ls_.resize(B, act_dim_);
    clipped_.resize(B, act_dim_);
    for (Eigen::Index i = 0; i < B; ++i)
      for (int j = 0; j < act_dim_; ++j) {
        mu_(i, j) = out(i, j);
        const S raw = out(i, act_dim_ + j);
        clipped_(i, j) = (raw < S(kLogStdMin) || raw > S(kLogStdMax)) ? S(0) : S(1);
        ls_(i, j) = std::clamp(raw, S(kLogStdMin), S(kLogStdMax));
      }
  }

  // reparameterised sample with the given standard-normal noise eps (batch × act_dim)
  void sample(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& eps) {
    head(X);
    resample(eps);
  }
  // a new sample from the last head (same observations, same parameters): what sample()
  // would give at those observations without running the network again
  void resample(const Eigen::Ref<const Mat<S>>& eps) {
    eps_ = eps;
    const Eigen::Index B = mu_.rows();
    z_.resize(B, act_dim_);
    u_.resize(B, act_dim_);
    logp_.resize(B);
    const S c = S(0.5 * std::log(2 * std::numbers::pi));
    for (Eigen::Index i = 0; i < B; ++i) {
      S lp = 0;
      for (int j = 0; j < act_dim_; ++j) {
        const S e = eps_(i, j), z = mu_(i, j) + std::exp(ls_(i, j)) * e;
        z_(i, j) = z;
        u_(i, j) = std::tanh(z);
        lp += -S(0.5) * e * e - ls_(i, j) - c - tanh_correction(z);
      }
      logp_(i) = lp;
    }
  }

  // log(1 − tanh² z) in its stable form
  static S tanh_correction(S z) { return S(2) * (S(std::numbers::ln2) - z - softplus(S(-2) * z)); }

  const Mat<S>& action() const { return u_; }                          // tanh z
  const Mat<S>& pre_tanh() const { return z_; }                        // z
  const Eigen::Matrix<S, Eigen::Dynamic, 1>& log_prob() const { return logp_; }

  // Σ_j log N(z_j; μ_j, σ_j) of given pre-tanh points under the last head (no tanh term)
  void gaussian_log_density(const Eigen::Ref<const Mat<S>>& Z, S* out) const {
    const S c = S(0.5 * std::log(2 * std::numbers::pi));
    for (Eigen::Index i = 0; i < Z.rows(); ++i) {
      S lp = 0;
      for (int j = 0; j < act_dim_; ++j) {
        const S e = (Z(i, j) - mu_(i, j)) * std::exp(-ls_(i, j));
        lp += -S(0.5) * e * e - ls_(i, j) - c;
      }
      out[i] = lp;
    }
  }

  // Gradient through the last sample() (and, optionally, through the Gaussian log-density
  // of fixed pre-tanh points Zf under the same head). Accumulates into net().grads().
  //   dU      dL/du (batch × act), or null
  //   dlogp   dL/dlog π (the squashed log-prob), or null
  //   dZ      extra dL/dz (batch × act), or null
  //   dgauss  dL/d[Σ log N(z; μ, σ)] of the sampled z (reparameterised: only −log σ varies), or null
  //   Zf, dfixed  points held fixed and dL/d[Σ log N(Zf; μ, σ)], or null
  void backward(const Mat<S>* dU, const S* dlogp, const Mat<S>* dZ = nullptr, const S* dgauss = nullptr,
                const Mat<S>* Zf = nullptr, const S* dfixed = nullptr) {
    const Eigen::Index B = u_.rows();
    dhead_.resize(B, 2 * act_dim_);
    for (Eigen::Index i = 0; i < B; ++i) {
      const S gl = dlogp ? dlogp[i] : S(0), gg = dgauss ? dgauss[i] : S(0);
      for (int j = 0; j < act_dim_; ++j) {
        const S u = u_(i, j), sd = std::exp(ls_(i, j));
        // d log π / dz = 2 tanh z (from the tanh correction); du/dz = 1 − u²
        S gz = gl * S(2) * u;
        if (dU) gz += (*dU)(i, j) * (S(1) - u * u);
        if (dZ) gz += (*dZ)(i, j);
        S gmu = gz;                              // dz/dμ = 1
        S gls = gz * sd * eps_(i, j) - gl - gg;  // dz/dlogσ = σε; d(−log σ)/dlogσ = −1
        if (Zf) {
          const S e = ((*Zf)(i, j) - mu_(i, j)) / sd;
          gmu += dfixed[i] * e / sd;
          gls += dfixed[i] * (e * e - S(1));
        }
        dhead_(i, j) = gmu;
        dhead_(i, act_dim_ + j) = gls * clipped_(i, j);
      }
    }
    net_.backward(dhead_);
  }

 private:
  static std::vector<int> sizes(int obs, int act, const std::vector<int>& hidden) {
    std::vector<int> s = {obs};
    s.insert(s.end(), hidden.begin(), hidden.end());
    s.push_back(2 * act);
    return s;
  }
  int act_dim_;
  Mlp<S> net_;
  Mat<S> mu_, ls_, clipped_, eps_, z_, u_, dhead_;
  Eigen::Matrix<S, Eigen::Dynamic, 1> logp_;
};

// KL(N(μ1, σ1) ‖ N(μ2, σ2)) summed over dims, for one row of each head
template <typename S>
S diag_gaussian_kl(const S* mu1, const S* ls1, const S* mu2, const S* ls2, int n) {
  S kl = 0;
  for (int j = 0; j < n; ++j) {
    const S v1 = std::exp(S(2) * ls1[j]), v2 = std::exp(S(2) * ls2[j]);
    kl += ls2[j] - ls1[j] + (v1 + (mu1[j] - mu2[j]) * (mu1[j] - mu2[j])) / (S(2) * v2) - S(0.5);
  }
  return kl;
}

}  // namespace fdpi::rl::nn
