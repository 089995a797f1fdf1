// Shared machinery of the FDPI-repo off-policy family (spec algorithms §11–§12):
// the squashed-Gaussian policy, twin critics with Polyak targets, auto-α, the SAC
// target, weighted MSE critic steps and a generic reparameterised policy loss over
// twin critics. Every loss has a value-only path (for finite-difference tests) and a
// gradient path (the update), computed by the same code.
#pragma once
#include <array>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/nn/critic.hpp"
#include "rl/nn/policy.hpp"

namespace fdpi::rl {

using nn::Mat;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// the settings every member of the family shares (spec §11, PAPER Table 1)
inline void declare_sac_settings(Settings& s) {
  s.def("hidden", 256, "hidden units per layer (2 layers, ReLU)", integer(1, 16384))
      .def("layers", 2, "hidden layers", integer(1, 16))
      .def("lr", 1e-4, "learning rate of every network and scalar (Adam)", positive(1))
      .def("gamma", 0.99, "reward discount", real(0, 1))
      .def("tau", 0.005, "Polyak rate of every target network", positive(1))
      .def("alpha0", 1.0, "initial entropy temperature", positive(1e6))
      .def("grad_clip", 40.0, "global gradient-norm clip per parameter group", real(0, 1e12))
      .def("batch", 256, "batch size", integer(1, 1e6))
      .def("target_entropy", 0, "target entropy; 0 means -dim(U)", real(-1e6, 1e6))
      .def("threads", 1, "threads for the env steps and for the independent networks of an update", integer(1, 256))
      .def("precision", 0,
           "GEMM inputs of every network: fp32, or bf16 (inputs rounded to bf16, fp32 accumulation; weights, Adam, "
           "activations and losses stay fp32; needs AVX512-BF16)",
           choice({"fp32", "bf16"}));
}

template <typename S>
class SacCommon {
 public:
  // which member of a twin a reduced value came from
  enum class Reduce { Min, Max, Mean };
  struct Twin {
    nn::Critic<S>* a;
    nn::Critic<S>* b;
    Reduce op;
    int col = 0;  // output column (DSAC-T: the mean)
  };

  SacCommon(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : obs_(obs_dim), act_(act_dim), gamma_(s["gamma"]), tau_(s["tau"]),
        target_entropy_(s["target_entropy"] != 0 ? s["target_entropy"] : -double(act_dim)),
        threads_(std::max(1, s.integer("threads"))), opt_(adam(s)), hidden_(size_t(s.integer("layers")), s.integer("hidden")),
        pi_(obs_dim, act_dim, hidden_), pi_opt_(pi_.net().num_params(), opt_),
        log_alpha_(std::log(s["alpha0"]), opt_), rng_(seed),
        prec_(s.has("precision") && s.integer("precision") == 1 ? nn::Precision::BF16 : nn::Precision::FP32) {
    if (prec_ == nn::Precision::BF16 && !std::is_same_v<S, float>)
      throw std::invalid_argument("precision=bf16 needs float networks");
    if (prec_ == nn::Precision::BF16 && !nn::gemm::bf16_supported())
      throw std::invalid_argument("precision=bf16 needs a CPU with AVX512-BF16 (libxsmm target '" +
                                  std::string(nn::gemm::target_arch()) + "'); use precision=fp32");
    pi_.net().init_truncated_normal(rng_);
    pi_.net().set_precision(prec_);
  }

  static nn::AdamConfig adam(const Settings& s) {
    nn::AdamConfig c;
    c.lr = s["lr"];
    c.clip_norm = s["grad_clip"];
    return c;
  }
  nn::Critic<S> make_critic(int out = 1) {
    nn::Critic<S> c(obs_, act_, hidden_, out, opt_);
    c.init(rng_);
    c.set_precision(prec_);
    return c;
  }

  double alpha() const { return std::exp(log_alpha_.value); }
  nn::SquashedGaussianPolicy<S>& pi() { return pi_; }
  sim::Rng& rng() { return rng_; }
  int act_dim() const { return act_; }
  int threads() const { return threads_; }
  nn::Precision precision() const { return prec_; }

  // standard-normal noise for a batch
  void noise(Mat<S>& e, Eigen::Index rows) {
    e.resize(rows, act_);
    for (Eigen::Index i = 0; i < e.size(); ++i) e.data()[i] = S(rng_.normal());
  }

  void act(nn::SquashedGaussianPolicy<S>& pi, const Mat<S>& X, const Mat<S>& eps, bool deterministic, Mat<S>& U) {
    if (deterministic) {
      pi.head(X);
      U = pi.mean().array().tanh().matrix();
    } else {
      pi.sample(X, eps);
      U = pi.action();
    }
  }

  // reduced twin value at (X, U) from the target nets, per sample
  void twin_target(const Twin& t, const Mat<S>& X, const Mat<S>& U, Vec<S>& out) {
    const Mat<S>* y[2];
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int m = 0; m < 2; ++m) y[m] = &(m == 0 ? t.a : t.b)->forward_target(X, U);
    out = y[0]->col(t.col);
    twin_gap_ = 0;
    for (Eigen::Index i = 0; i < out.size(); ++i) {
      twin_gap_ += std::abs(double(out(i)) - double((*y[1])(i, t.col)));
      const S other = (*y[1])(i, t.col);
      out(i) = t.op == Reduce::Min   ? std::min(out(i), other)
               : t.op == Reduce::Max ? std::max(out(i), other)
                                     : S(0.5) * (out(i) + other);
    }
    twin_gap_ /= double(std::max<Eigen::Index>(1, out.size()));
  }
  // mean |member a − member b| of the last twin_target()
  double last_twin_gap() const { return twin_gap_; }

  // eq. (10) target: y_Q = r + (1−d)γ(min(Q̄1, Q̄2)(x', a') − α log π(a'|x')), a' from the
  // current policy with noise eps_next; r may be penalised by the caller
  void sac_target(const Batch<S>& b, const Vec<S>& r, const Twin& q, const Mat<S>& eps_next, Vec<S>& y) {
    pi_.sample(b.x2, eps_next);
    next_u_ = pi_.action();
    next_logp_ = pi_.log_prob();
    twin_target(q, b.x2, next_u_, y);
    const S a = S(alpha());
    for (Eigen::Index i = 0; i < y.size(); ++i)
      y(i) = r(i) + (S(1) - b.d(i)) * S(gamma_) * (y(i) - a * next_logp_(i));
  }
  // the next actions of the last sac_target() (shared by other targets of the same update)
  const Mat<S>& next_action() const { return next_u_; }

  // CDF target (spec §15): y = c + (1−d)(1−c)γ_c·clip(G̃(x', a'), 0, 1), G̃ a reduced twin;
  // with clip_low false the bootstrap is only capped at 1 (min(G̃, 1))
  void cdf_target(const Batch<S>& b, const Twin& g, const Mat<S>& next_u, double gamma_c, Vec<S>& y,
                  bool clip_low = true) {
    twin_target(g, b.x2, next_u, y);
    const S lo = clip_low ? S(0) : -std::numeric_limits<S>::infinity();
    for (Eigen::Index i = 0; i < y.size(); ++i)
      y(i) = b.c(i) + (S(1) - b.d(i)) * (S(1) - b.c(i)) * S(gamma_c) * std::clamp(y(i), lo, S(1));
  }

  // weighted MSE L = mean_B w·(Q(x,u) − y)²; with grad, dL/dθ goes into c's gradients
  double mse(nn::Critic<S>& c, const Batch<S>& b, const Vec<S>& y, const Vec<S>* w, bool grad) {
    const Mat<S>& q = c.forward(b.x, b.u);
    const Eigen::Index B = y.size();
    double loss = 0;
    Mat<S>& dy = c.scratch();
    dy.resize(B, 1);
    for (Eigen::Index i = 0; i < B; ++i) {
      const double wi = w ? double((*w)(i)) : 1.0, e = double(q(i, 0)) - double(y(i));
      loss += wi * e * e;
      dy(i, 0) = S(2 * wi * e / double(B));
    }
    if (grad) {
      c.zero_grad();
      c.backward(dy);
    }
    return loss / double(B);
  }

  // one weighted-MSE Adam step for each of n critics (critic i regresses on *ys[i]);
  // independent networks, so they run in parallel; losses[i] receives each loss
  void mse_steps(nn::Critic<S>* const* cs, const Vec<S>* const* ys, int n, const Batch<S>& b, const Vec<S>* w,
                 double* losses) {
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int i = 0; i < n; ++i) {
      losses[i] = mse(*cs[i], b, *ys[i], w, true);
      cs[i]->step();
    }
  }

  // Generic reparameterised policy loss over twin critics (spec §11: the critics are the
  // freshly updated ones, held fixed). f(i, vals, logp, dvals, dlogp) returns sample i's
  // loss term and its derivatives w.r.t. each twin's reduced value and log π; the loss is
  // the sum of the terms (f includes the 1/B). With grad, dL/dθ goes into pi's gradients.
  template <typename F>
  double policy_loss(nn::SquashedGaussianPolicy<S>& pi, const Mat<S>& X, const Mat<S>& eps,
                     std::initializer_list<Twin> twins, F&& f, bool grad) {
    const double loss = policy_eval(pi, X, eps, twins, f, grad);
    if (grad) {
      pi.net().zero_grad();
      pi.backward(&du_, dlogp_.data());
    }
    return loss;
  }

  // The first half of policy_loss(): sample, evaluate the twins and f, and (with grad)
  // leave dL/du and dL/dlog π in action_grad() and logp_grad() for the caller's backward.
  template <typename F>
  double policy_eval(nn::SquashedGaussianPolicy<S>& pi, const Mat<S>& X, const Mat<S>& eps,
                     std::initializer_list<Twin> twins, F&& f, bool grad) {
    pi.sample(X, eps);
    const Eigen::Index B = X.rows();
    const int K = int(twins.size());
    const Twin* tw = twins.begin();
    // every member's forward at (x, a): independent networks, in parallel
    const Mat<S>* ys[8];
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int j = 0; j < 2 * K; ++j) ys[j] = &(j % 2 == 0 ? tw[j / 2].a : tw[j / 2].b)->forward(X, pi.action());
    if (K != cur_k_) {  // workspaces per twin count: swapping them in keeps them allocated
      if (cur_k_ >= 0) vals_.swap(park_vals_[cur_k_]), dvals_.swap(park_dvals_[cur_k_]), pick_a_.swap(park_pick_[cur_k_]);
      vals_.swap(park_vals_[K]), dvals_.swap(park_dvals_[K]), pick_a_.swap(park_pick_[K]);
      cur_k_ = K;
    }
    vals_.resize(B, K);
    pick_a_.resize(B, K);
    for (int k = 0; k < K; ++k) {
      const int col = tw[k].col;
      for (Eigen::Index i = 0; i < B; ++i) {
        const S va = (*ys[2 * k])(i, col), vb = (*ys[2 * k + 1])(i, col);
        const bool a = tw[k].op == Reduce::Min ? va <= vb : va >= vb;
        pick_a_(i, k) = a;
        vals_(i, k) = a ? va : vb;
      }
    }
    dvals_.setZero(B, K);
    dlogp_.resize(B);
    double loss = 0;
    for (Eigen::Index i = 0; i < B; ++i) {
      S dl = 0;
      loss += double(f(i, &vals_(i, 0), pi.log_prob()(i), &dvals_(i, 0), dl));
      dlogp_(i) = dl;
    }
    if (!grad) return loss;
    // dL/du through each member (its activations are still those of the forward above)
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int j = 0; j < 2 * K; ++j) {
      const int k = j / 2;
      nn::Critic<S>* c = j % 2 == 0 ? tw[k].a : tw[k].b;
      Mat<S>& dy = c->scratch();
      dy.setZero(B, c->net().out_dim());
      for (Eigen::Index i = 0; i < B; ++i)
        if (bool(pick_a_(i, k)) == (j % 2 == 0)) dy(i, tw[k].col) = dvals_(i, k);
      c->backward_action(dy, c->scratch_du());
    }
    du_.setZero(B, act_);
    for (int j = 0; j < 2 * K; ++j) du_ += (j % 2 == 0 ? tw[j / 2].a : tw[j / 2].b)->scratch_du();  // fixed order
    return loss;
  }
  const Mat<S>& action_grad() const { return du_; }
  const Vec<S>& logp_grad() const { return dlogp_; }

  // reduced twin values of the last policy_loss() (batch × twins)
  const Mat<S>& policy_values() const { return vals_; }

  // α loss −log α·(mean log π + H_target): one Adam step on log α
  void alpha_step(double mean_logp) { log_alpha_.step(-(mean_logp + target_entropy_)); }

  double step_policy() { return pi_opt_.step(pi_.net().params().data(), pi_.net().grads().data()); }
  // the π step on the gradients of the last policy loss, then the α step on that sample's
  // (unweighted) mean log π; returns the mean log π
  double step_policy_and_alpha() {
    step_policy();
    const double mean_logp = pi_.log_prob().mean();
    alpha_step(mean_logp);
    return mean_logp;
  }

  void persist(sim::StateIO& io) {
    pi_.persist(io);
    pi_opt_.persist(io);
    log_alpha_.persist(io);
    io.val("sac.rng", rng_);
  }

  double gamma() const { return gamma_; }
  double tau() const { return tau_; }
  nn::AdamConfig opt() const { return opt_; }
  const std::vector<int>& hidden() const { return hidden_; }
  nn::ScalarParam& log_alpha() { return log_alpha_; }

 private:
  int obs_, act_;
  double gamma_, tau_, target_entropy_;
  int threads_;
  nn::AdamConfig opt_;
  std::vector<int> hidden_;
  nn::SquashedGaussianPolicy<S> pi_;
  nn::Adam<S> pi_opt_;
  nn::ScalarParam log_alpha_;
  sim::Rng rng_;
  nn::Precision prec_;
  // workspaces
  Mat<S> next_u_, vals_, dvals_, du_;
  Eigen::Matrix<uint8_t, Eigen::Dynamic, Eigen::Dynamic> pick_a_;
  double twin_gap_ = 0;
  int cur_k_ = -1;  // twin count of the workspaces above; the others are parked by count
  std::array<Mat<S>, 9> park_vals_, park_dvals_;
  std::array<Eigen::Matrix<uint8_t, Eigen::Dynamic, Eigen::Dynamic>, 9> park_pick_;
  Vec<S> next_logp_, dlogp_;
};

}  // namespace fdpi::rl
