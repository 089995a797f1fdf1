// A critic on concat(x, u) with its Polyak target copy and its own Adam (one parameter
// group, clipped at global norm 40). Used for Q, cost-Q, the CDFs G, G_r, G_d, and the
// distributional DSAC-T head (two outputs).
#pragma once
#include <vector>

#include "rl/nn/adam.hpp"
#include "rl/nn/mlp.hpp"

namespace fdpi::rl::nn {

template <typename S>
class Critic {
 public:
  Critic(int obs_dim, int act_dim, const std::vector<int>& hidden, int out_dim, AdamConfig opt)
      : obs_(obs_dim), act_(act_dim), net_(sizes(obs_dim + act_dim, hidden, out_dim)),
        target_(sizes(obs_dim + act_dim, hidden, out_dim)), adam_(net_.num_params(), opt) {}

  Mlp<S>& net() { return net_; }
  Mlp<S>& target() { return target_; }
  void set_precision(Precision p) {
    net_.set_precision(p);
    target_.set_precision(p);
  }
  void init(sim::Rng& rng) {
    net_.init_truncated_normal(rng);
    target_.params() = net_.params();
  }

  // outputs of the online net at (X, U) (batch × out); keeps what backward() needs
  const Mat<S>& forward(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& U) {
    concat(X, U);
    return net_.forward(in_);
  }
  // outputs of the target net (no backward)
  const Mat<S>& forward_target(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& U) {
    concat(X, U);
    return target_.forward(in_);
  }
  // dL/dθ (accumulated) and, if dU is given, dL/du for the last forward()
  void backward(const Eigen::Ref<const Mat<S>>& dY, Mat<S>* dU = nullptr) {
    if (!dU) {
      net_.backward(dY);
      return;
    }
    net_.backward(dY, &din_);
    dU->resize(din_.rows(), act_);
    *dU = din_.rightCols(act_);
  }
  // dL/du only for the last forward(): the critic held fixed (no parameter gradients)
  void backward_action(const Eigen::Ref<const Mat<S>>& dY, Mat<S>& dU) { net_.backward_input(dY, obs_, dU); }
  void zero_grad() { net_.zero_grad(); }
  // per-critic scratch for the losses (so that critics can be trained in parallel)
  Mat<S>& scratch() { return dy_; }
  Mat<S>& scratch_du() { return du_; }
  // one Adam step on the accumulated gradients; returns their norm before clipping
  double step() { return adam_.step(net_.params().data(), net_.grads().data()); }
  void polyak(double tau) { nn::polyak(target_.params(), net_.params(), tau); }
  void persist(sim::StateIO& io) {
    net_.persist(io);
    target_.persist(io);
    adam_.persist(io);
  }

 private:
  static std::vector<int> sizes(int in, const std::vector<int>& hidden, int out) {
    std::vector<int> s = {in};
    s.insert(s.end(), hidden.begin(), hidden.end());
    s.push_back(out);
    return s;
  }
  void concat(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& U) {
    in_.resize(X.rows(), obs_ + act_);
    in_.leftCols(obs_) = X;
    in_.rightCols(act_) = U;
  }
  int obs_, act_;
  Mlp<S> net_, target_;
  Adam<S> adam_;
  Mat<S> in_, din_, dy_, du_;
};

// one scalar parameter (log α, a multiplier, log c_g) with its own Adam
struct ScalarParam {
  double value;
  Adam<double> adam;
  ScalarParam(double v, AdamConfig opt) : value(v), adam(1, opt) {}
  void step(double grad) { adam.step(&value, &grad); }
  void persist(sim::StateIO& io) {
    io.val("scalar.value", value);
    adam.persist(io);
  }
};

}  // namespace fdpi::rl::nn
