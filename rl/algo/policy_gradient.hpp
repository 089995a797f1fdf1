// The OmniSafe on-policy learner base (spec algorithms §2.3–§2.4): a Gaussian actor with
// state-independent log σ, critics V_r and V_c (64×64 tanh), and the first-order loop:
// update_iters passes over shuffled minibatches, each minibatch one V_r step, one V_c step
// (when the algorithm uses the cost) and one actor step on the algorithm's loss; after each
// pass the mean KL(π_old ‖ π_θ) (summed over action dims) stops the loop above target_kl.
// The actor lr decays linearly to 0 over the epochs. Subclasses supply the surrogate
// advantage and the actor loss (PPO §3, PPO-Lag §4, …).
#pragma once
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/algo/settings.hpp"
#include "rl/buffer/rollout.hpp"
#include "rl/nn/adam.hpp"
#include "rl/nn/gaussian_policy.hpp"

namespace fdpi::rl {

// settings shared by the first-order family (OmniSafe defaults, §2.7; the paper's epoch)
inline Settings on_policy_settings() {
  Settings s;
  s.def("steps", 1e6, "total env steps", integer(1, 1e10))
      .def("steps_per_epoch", 4000, "env steps per epoch (paper runs 4000; OmniSafe default 20000)", integer(1, 1e8))
      .def("gamma", 0.99, "discount (reward and cost, as OmniSafe)", real(0, 1))
      .def("lam", 0.95, "GAE λ for the reward", real(0, 1))
      .def("lam_c", 0.95, "GAE λ for the cost", real(0, 1))
      .def("update_iters", 40, "passes over the epoch batch", integer(1, 1e5))
      .def("batch", 64, "minibatch size", integer(1, 1e6))
      .def("target_kl", 0.02, "KL early-stop threshold", positive(1e6))
      .def("kl_early_stop", 1, "stop the passes once KL > target_kl (1 on, 0 off)", flag())
      .def("clip", 0.2, "PPO ratio clip ε", positive(10))
      .def("actor_lr", 3e-4, "actor Adam lr (decays linearly to 0)", positive(1))
      .def("critic_lr", 3e-4, "critic Adam lr", positive(1))
      .def("critic_norm_coef", 0.001, "weight-decay term on critic parameters", real(0, 1e6))
      .def("max_grad_norm", 40, "global grad-norm clip per network", real(0, 1e12))
      .def("hidden", 64, "hidden width (two tanh layers)", integer(1, 16384))
      .def("obs_normalize", 1, "running observation normaliser (1 on, 0 off)", flag())
      .def("cost_limit", 0, "cost limit d (paper: 0)", real(0, 1e9))
      .def("eval_every", 1, "epochs between progress rows", integer(1, 1e10))
      .def("stat_window", 0,
           "episodes in the window of the logged EpRet/EpCost/EpLen and of the multipliers' J_C (0: the "
           "epoch's own, as the authors' fork; 100: upstream OmniSafe's window, which crosses epochs)",
           integer(0, 1e6));
  return s;
}

// Ĵ_C of an epoch, refused when no episode finished in it (or, with stat_window, none yet in the
// window; every multiplier and cost rule needs it; upstream OmniSafe asserts here)
inline double epoch_cost(double mean_ep_cost) {
  if (!std::isfinite(mean_ep_cost))
    throw NonFinite("Metrics/EpCost is undefined (no episode finished this epoch, or none yet in the stat_window): "
                    "raise steps_per_epoch");
  return mean_ep_cost;
}

// OmniSafe's penalised advantage (A^R − k·A^C)/(1 + k) (PPO-Lag, RCPO, FOCOPS: k = λ; IPO: κ_e)
template <typename V>
void mixed_advantage(const V& adv_r, const V& adv_c, double k, V& out) {
  using S = typename V::Scalar;
  out = (adv_r - S(k) * adv_c) / (S(1) + S(k));
}

// The on-policy learner interface the trainer drives.
template <typename S>
class OnPolicyAlgorithm {
 public:
  virtual ~OnPolicyAlgorithm() = default;
  // a sampled (or deterministic μ) action, its log-probability, and V_r, V_c for one obs row
  virtual void act(const float* x, sim::Rng& rng, float* u, double& logp, double& vr, double& vc) = 0;
  virtual void values(const float* x, double& vr, double& vc) = 0;
  // one epoch's update; mean_ep_cost is Ĵ_C of the epoch's finished episodes
  virtual void update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) = 0;
  // after each epoch (lr decay)
  virtual void end_epoch(int epoch, int epochs) = 0;
  virtual std::vector<std::string> metric_names() const = 0;
  virtual std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() = 0;
  // the whole learner state for checkpoints (taken between epochs)
  virtual void persist(sim::StateIO& io) = 0;
};

template <typename S>
class PolicyGradient : public OnPolicyAlgorithm<S> {
 public:
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  using Mat = nn::Mat<S>;

  PolicyGradient(int obs, int act, const Settings& s, uint64_t seed, bool use_cost)
      : s_(s), use_cost_(use_cost), rng_(seed), init_rng_(sim::derive_seed(seed, 1)),
        pi_(obs, act, {s.integer("hidden"), s.integer("hidden")}, init_rng_),
        vr_({obs, s.integer("hidden"), s.integer("hidden"), 1}, nn::Activation::Tanh),
        vc_({obs, s.integer("hidden"), s.integer("hidden"), 1}, nn::Activation::Tanh),
        pi_adam_(pi_.mean_net().num_params(), {s["actor_lr"], 0.9, 0.999, 1e-8, 0.0}),
        std_adam_(size_t(act), {s["actor_lr"], 0.9, 0.999, 1e-8, 0.0}),
        vr_adam_(vr_.num_params(), {s["critic_lr"], 0.9, 0.999, 1e-8, s["max_grad_norm"]}),
        vc_adam_(vc_.num_params(), {s["critic_lr"], 0.9, 0.999, 1e-8, s["max_grad_norm"]}),
        actor_lr0_(s["actor_lr"]), critic_norm_coef_(s["critic_norm_coef"]), x1_(1, obs) {
    vr_.init_kaiming_uniform(init_rng_);
    vc_.init_kaiming_uniform(init_rng_);
  }

  void act(const float* x, sim::Rng& rng, float* u, double& logp, double& vr, double& vc) override {
    for (int j = 0; j < x1_.cols(); ++j) x1_(0, j) = S(x[j]);
    const Mat& mu = pi_.forward(x1_);
    u1_.resize(1, pi_.act_dim());
    for (int d = 0; d < pi_.act_dim(); ++d) {
      u1_(0, d) = mu(0, d) + std::exp(pi_.log_std()[d]) * S(rng.normal());
      u[d] = float(u1_(0, d));
    }
    pi_.log_prob(mu, u1_, lp1_);
    logp = double(lp1_(0));
    values(x, vr, vc);
  }

  void values(const float* x, double& vr, double& vc) override {
    for (int j = 0; j < x1_.cols(); ++j) x1_(0, j) = S(x[j]);
    vr = double(vr_.forward(x1_)(0, 0));
    vc = double(vc_.forward(x1_)(0, 0));
  }

  // the deterministic (evaluation) action μ(x)
  void mean_action(const float* x, float* u) {
    for (int j = 0; j < x1_.cols(); ++j) x1_(0, j) = S(x[j]);
    const Mat& mu = pi_.forward(x1_);
    for (int d = 0; d < pi_.act_dim(); ++d) u[d] = float(mu(0, d));
  }

  // §2.4: the first-order loop
  void update(const RolloutBatch<S>& b, double mean_ep_cost, Metrics& m) override {
    before_update(mean_ep_cost, m);
    const int n = b.size(), mb = s_.integer("batch"), iters = s_.integer("update_iters");
    surrogate_advantage(b.adv_r, b.adv_c, adv_);
    // π_old on the whole batch, for the KL early stop
    mu_old_ = pi_.forward(b.x);
    log_std_old_ = pi_.log_std();
    idx_.resize(n);
    double loss_pi = 0, loss_vr = 0, loss_vc = 0, ratio = 0, kl = 0;
    int steps = 0, stop_iter = iters;
    for (int it = 0; it < iters; ++it) {
      std::iota(idx_.begin(), idx_.end(), 0);
      for (int i = n - 1; i > 0; --i) std::swap(idx_[i], idx_[rng_.below(uint64_t(i) + 1)]);
      for (int st = 0; st < n; st += mb) {
        const int k = std::min(mb, n - st);
        gather(b, st, k);
        loss_vr += critic_step(vr_, vr_adam_, ret_r_mb_);
        if (use_cost_) loss_vc += critic_step(vc_, vc_adam_, ret_c_mb_);
        double r = 0;
        loss_pi += actor_step(r);
        ratio += r;
        ++steps;
      }
      kl = double(pi_.mean_kl_from(mu_old_, log_std_old_, pi_.forward(b.x)));
      if (!std::isfinite(kl)) throw NonFinite("Train/KL is not finite in the first-order update");
      if (s_.flag("kl_early_stop") && kl > s_["target_kl"]) {
        stop_iter = it + 1;
        break;
      }
    }
    m.put("Loss/Loss_pi", loss_pi / steps);
    m.put("Loss/Loss_reward_critic", loss_vr / steps);
    if (use_cost_) m.put("Loss/Loss_cost_critic", loss_vc / steps);
    m.put("Train/KL", kl);
    m.put("Train/StopIter", stop_iter);
    m.put("Train/PolicyRatio", ratio / steps);
    m.put("Train/Entropy", double(pi_.entropy()));
    double sd = 0;
    for (S l : pi_.log_std()) sd += std::exp(double(l));
    m.put("Train/PolicyStd", sd / pi_.act_dim());
    m.put("Train/LR", pi_adam_.lr());
  }

  void end_epoch(int epoch, int epochs) override {
    const double lr = actor_lr0_ * (1.0 - double(epoch + 1) / epochs);  // linear decay to 0
    pi_adam_.set_lr(lr);
    std_adam_.set_lr(lr);
  }

  void persist(sim::StateIO& io) override {
    io.val("pg.rng", rng_);
    io.val("pg.init_rng", init_rng_);
    pi_.persist(io);
    vr_.persist(io);
    vc_.persist(io);
    for (nn::Adam<S>* a : {&pi_adam_, &std_adam_, &vr_adam_, &vc_adam_}) a->persist(io);
  }

  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() override {
    return {{"actor.mu", &pi_.mean_net().params()}, {"actor.log_std", &pi_.log_std()},
            {"critic.reward", &vr_.params()}, {"critic.cost", &vc_.params()}};
  }

  nn::GaussianPolicy<S>& policy() { return pi_; }
  nn::Mlp<S>& reward_critic() { return vr_; }
  nn::Mlp<S>& cost_critic() { return vc_; }

  // the actor loss of one minibatch and dL/d log π per row (the algorithm's objective);
  // ratio = exp(log π − log π_old), adv the surrogate advantage
  virtual double actor_loss(const Vec& logp, const Vec& logp_old, const Vec& adv, Vec& dlogp, double& mean_ratio) = 0;

 protected:
  // the advantage the actor loss sees (PPO: A^R; PPO-Lag: (A^R − λA^C)/(1 + λ))
  virtual void surrogate_advantage(const Vec& adv_r, const Vec& adv_c, Vec& out) { out = adv_r; (void)adv_c; }
  // once per epoch before the passes (the Lagrange update)
  virtual void before_update(double mean_ep_cost, Metrics& m) { (void)mean_ep_cost, (void)m; }

  // V step: loss = mean (V − target)² + coef·Σ w² over every parameter; clip, Adam
  double critic_step(nn::Mlp<S>& v, nn::Adam<S>& adam, const Vec& target) {
    const Mat& out = v.forward(x_mb_);
    const int k = int(target.size());
    gv_.resize(k, 1);
    double loss = 0;
    for (int i = 0; i < k; ++i) {
      const double e = double(out(i, 0)) - double(target(i));
      loss += e * e / k;
      gv_(i, 0) = S(2 * e / k);
    }
    v.zero_grad();
    v.backward(gv_);
    const double coef = critic_norm_coef_;
    auto& p = v.params();
    auto& g = v.grads();
    double reg = 0;
    for (size_t j = 0; j < p.size(); ++j) {
      reg += double(p[j]) * double(p[j]);
      g[j] += S(2 * coef) * p[j];
    }
    loss += coef * reg;
    if (!std::isfinite(loss)) throw NonFinite("a critic loss is not finite");
    adam.step(p.data(), g.data());
    return loss;
  }

  // a loss term on μ and log σ directly (FOCOPS, CUP: KL to a reference policy); adds its
  // dL/dμ into dmu (resized by the callee when used) and dL/dlog σ into the policy; returns
  // its value, or false-y `used` when the algorithm has none
  virtual double actor_extra(const Mat& mu, Mat& dmu, bool& used) {
    (void)mu, (void)dmu;
    used = false;
    return 0;
  }


 public:
  // the algorithm's actor loss on the current minibatch and its gradients in the policy's
  // grads (no step): the piece the finite-difference tests check
  double actor_objective(double& mean_ratio) {
    const Mat& mu = pi_.forward(x_mb_);
    pi_.log_prob(mu, u_mb_, logp_mb_);
    double loss = actor_loss(logp_mb_, logp_old_mb_, adv_mb_, dlogp_, mean_ratio);
    pi_.zero_grad();
    bool extra = false;
    loss += actor_extra(mu, dmu_, extra);
    if (!std::isfinite(loss)) throw NonFinite("Loss/Loss_pi is not finite");
    pi_.backward_log_prob(mu, u_mb_, dlogp_, extra ? &dmu_ : nullptr);
    return loss;
  }

  // set up the minibatch of rows [first, first + k) of b in order, with π_old = the current
  // policy and the algorithm's surrogate advantage (tests)
  void set_minibatch(const RolloutBatch<S>& b, int first, int k) {
    surrogate_advantage(b.adv_r, b.adv_c, adv_);
    mu_old_ = pi_.forward(b.x);
    log_std_old_ = pi_.log_std();
    idx_.resize(b.size());
    std::iota(idx_.begin(), idx_.end(), 0);
    gather(b, first, k);
  }

 protected:
  // actor step on the algorithm's loss; global-norm clip over μ net and log σ together
  double actor_step(double& mean_ratio) {
    const double loss = actor_objective(mean_ratio);
    auto& g = pi_.mean_net().grads();
    auto& gs = pi_.dlog_std();
    double sq = 0;
    for (S x : g) sq += double(x) * x;
    for (S x : gs) sq += double(x) * x;
    const double norm = std::sqrt(sq), clip = s_["max_grad_norm"];
    if (clip > 0 && norm > clip) {
      const S sc = S(clip / norm);
      for (S& x : g) x *= sc;
      for (S& x : gs) x *= sc;
    }
    pi_adam_.step(pi_.mean_net().params().data(), g.data());
    std_adam_.step(pi_.log_std().data(), gs.data());
    return loss;
  }

  // the minibatch workspaces come in two sets, for the full minibatch size and for the last,
  // partial one of each pass: switching swaps them (O(1), no allocation) instead of resizing
  struct MinibatchWork {
    Mat x, u, gv, dmu;
    Vec logp_old, adv, ret_r, ret_c, logp, dlogp;
    std::vector<int> rows;
    int size = -1;
  };
  virtual void swap_minibatch_work() {
    x_mb_.swap(parked_.x), u_mb_.swap(parked_.u), gv_.swap(parked_.gv), dmu_.swap(parked_.dmu);
    logp_old_mb_.swap(parked_.logp_old), adv_mb_.swap(parked_.adv), ret_r_mb_.swap(parked_.ret_r);
    ret_c_mb_.swap(parked_.ret_c), logp_mb_.swap(parked_.logp), dlogp_.swap(parked_.dlogp);
    mb_rows_.swap(parked_.rows);
    pi_.swap_workspace();
    std::swap(mb_size_, parked_.size);
  }

  void gather(const RolloutBatch<S>& b, int st, int k) {
    if (k != mb_size_) {
      swap_minibatch_work();  // the other size's set (empty the first time)
      mb_size_ = k;
    }
    x_mb_.resize(k, b.x.cols());
    u_mb_.resize(k, b.u.cols());
    logp_old_mb_.resize(k), adv_mb_.resize(k), ret_r_mb_.resize(k), ret_c_mb_.resize(k);
    mb_rows_.resize(k);
    for (int i = 0; i < k; ++i) {
      const int j = idx_[st + i];
      mb_rows_[i] = j;
      x_mb_.row(i) = b.x.row(j);
      u_mb_.row(i) = b.u.row(j);
      logp_old_mb_(i) = b.logp(j);
      adv_mb_(i) = adv_(j);
      ret_r_mb_(i) = b.ret_r(j);
      ret_c_mb_(i) = b.ret_c(j);
    }
  }

  Settings s_;
  bool use_cost_;
  sim::Rng rng_, init_rng_;
  nn::GaussianPolicy<S> pi_;
  nn::Mlp<S> vr_, vc_;
  nn::Adam<S> pi_adam_, std_adam_, vr_adam_, vc_adam_;
  double actor_lr0_, critic_norm_coef_;
  // workspaces
  Mat x1_, u1_, mu_old_, x_mb_, u_mb_, gv_, dmu_;
  std::vector<int> mb_rows_;  // batch rows of the current minibatch
  int mb_size_ = -1;          // rows of the current minibatch workspaces
  MinibatchWork parked_;      // the other set
  Vec lp1_, adv_, logp_mb_, logp_old_mb_, adv_mb_, ret_r_mb_, ret_c_mb_, dlogp_;
  nn::ParamVec<S> log_std_old_;
  std::vector<int> idx_;
};

}  // namespace fdpi::rl
