// Adam (β1 0.9, β2 0.999, eps 1e-8) applied after global-norm gradient clipping, one
// instance per parameter group (spec algorithms §11: clip at 40, then Adam). Polyak
// averaging for target networks.
// Moments that fall below the smallest normal float are set to 0: a unit whose gradient
// stays 0 (a dead ReLU) would otherwise keep m and v subnormal for good (β·x rounds back
// to the smallest subnormal), and x86 arithmetic on subnormals is many times slower. A
// flushed m would have stepped p by less than 10·lr·FLT_MIN/eps (≈ 1.2e-29·lr), so only a
// parameter that is itself that small takes other bits. Such parameters exist (PPO has some
// at ±1e-34, swinging in sign as they decay) and their bits reach PPO's results: this
// changed PPO's and PPO-Lag's quick-campaign numbers, not SAC's, CPO's or FCSRL's.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "sim/core/state_io.hpp"

namespace fdpi::rl::nn {

struct AdamConfig {
  double lr = 1e-4;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  double clip_norm = 40.0;  // global norm over the group; <= 0 disables
};

template <typename Scalar>
class Adam {
 public:
  using Arr = Eigen::Array<Scalar, Eigen::Dynamic, 1>;
  Adam(size_t n, AdamConfig cfg = {}) : cfg_(cfg), m_(Arr::Zero(Eigen::Index(n))), v_(Arr::Zero(Eigen::Index(n))) {}

  // global L2 norm of g
  // (eight partial sums, i mod 8, added in a fixed order: independent chains the compiler
  // can vectorise, where one chain waits an add latency per element)
  static double global_norm(const Scalar* g, size_t n) {
    double part[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
      for (int j = 0; j < 8; ++j) part[j] += double(g[i + j]) * double(g[i + j]);
    for (; i < n; ++i) part[i % 8] += double(g[i]) * double(g[i]);
    const double s = ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]));
    return std::sqrt(s);
  }

  // one step on params p with gradients g (both of the group's size); returns the
  // gradient norm before clipping. Uses the equivalent form
  //   p ← p − (lr·√(1−β2ᵗ)/(1−β1ᵗ))·m / (√v + eps·√(1−β2ᵗ))
  // of p ← p − lr·m̂/(√v̂ + eps), vectorised over the group.
  double step(Scalar* p, const Scalar* g) {
    const Eigen::Index n = m_.size();
    const double norm = global_norm(g, size_t(n));
    const double scale = (cfg_.clip_norm > 0 && norm > cfg_.clip_norm) ? cfg_.clip_norm / norm : 1.0;
    ++t_;
    const double bc1 = 1 - std::pow(cfg_.beta1, double(t_)), bc2 = 1 - std::pow(cfg_.beta2, double(t_));
    const Scalar lr_t = Scalar(cfg_.lr * std::sqrt(bc2) / bc1), eps_t = Scalar(cfg_.eps * std::sqrt(bc2));
    const Scalar b1 = Scalar(cfg_.beta1), b2 = Scalar(cfg_.beta2), sc = Scalar(scale);
    const Scalar c1 = (Scalar(1) - b1) * sc, c2 = Scalar(1) - b2;
    const Scalar tiny = std::numeric_limits<Scalar>::min();
    Scalar* m = m_.data();
    Scalar* v = v_.data();
#pragma omp simd
    for (Eigen::Index i = 0; i < n; ++i) {  // one pass over the group
      const Scalar gi = sc * g[i];
      const Scalar mi = b1 * m[i] + c1 * g[i], vi = b2 * v[i] + c2 * (gi * gi);
      m[i] = std::abs(mi) < tiny ? Scalar(0) : mi;  // no subnormal moments (above)
      v[i] = vi < tiny ? Scalar(0) : vi;
      p[i] -= lr_t * m[i] / (std::sqrt(v[i]) + eps_t);
    }
    return norm;
  }

  long steps() const { return t_; }
  const Arr& first_moment() const { return m_; }
  const Arr& second_moment() const { return v_; }
  // moments, step count and the (possibly annealed) learning rate
  void persist(sim::StateIO& io) {
    io.dense("adam.m", m_);
    io.dense("adam.v", v_);
    io.val("adam.t", t_);
    io.val("adam.lr", cfg_.lr);
  }
  void set_lr(double lr) { cfg_.lr = lr; }
  double lr() const { return cfg_.lr; }

 private:
  AdamConfig cfg_;
  Arr m_, v_;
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
