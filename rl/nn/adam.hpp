// Adam (β1 0.9, β2 0.999, eps 1e-8) applied after global-norm gradient clipping, one
// instance per parameter group (spec algorithms §11: clip at 40, then Adam). Polyak
// averaging for target networks.
#pragma once
#include <cmath>
#include <vector>

namespace fdpi::rl::nn {

struct AdamConfig {
  double lr = 1e-4;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  double clip_norm = 40.0;  // global norm over the group; <= 0 disables
};

template <typename Scalar>
class Adam {
 public:
  Adam(size_t n, AdamConfig cfg = {}) : cfg_(cfg), m_(n, 0.0), v_(n, 0.0) {}

  // global L2 norm of g
  static double global_norm(const Scalar* g, size_t n) {
    double s = 0;
    for (size_t i = 0; i < n; ++i) s += double(g[i]) * double(g[i]);
    return std::sqrt(s);
  }

  // one step on params p with gradients g (both of the group's size); returns the
  // gradient norm before clipping
  double step(Scalar* p, const Scalar* g) {
    const size_t n = m_.size();
    const double norm = global_norm(g, n);
    const double scale = (cfg_.clip_norm > 0 && norm > cfg_.clip_norm) ? cfg_.clip_norm / norm : 1.0;
    ++t_;
    const double bc1 = 1 - std::pow(cfg_.beta1, double(t_)), bc2 = 1 - std::pow(cfg_.beta2, double(t_));
    for (size_t i = 0; i < n; ++i) {
      const double gi = double(g[i]) * scale;
      m_[i] = cfg_.beta1 * m_[i] + (1 - cfg_.beta1) * gi;
      v_[i] = cfg_.beta2 * v_[i] + (1 - cfg_.beta2) * gi * gi;
      const double mhat = m_[i] / bc1, vhat = v_[i] / bc2;
      p[i] = Scalar(double(p[i]) - cfg_.lr * mhat / (std::sqrt(vhat) + cfg_.eps));
    }
    return norm;
  }

  long steps() const { return t_; }

 private:
  AdamConfig cfg_;
  std::vector<double> m_, v_;
  long t_ = 0;
};

// target ← τ·source + (1 − τ)·target
template <typename V>
void polyak(V& target, const V& source, double tau) {
  using Scalar = typename V::value_type;
  for (size_t i = 0; i < target.size(); ++i)
    target[i] = Scalar(tau * double(source[i]) + (1 - tau) * double(target[i]));
}

}  // namespace fdpi::rl::nn
