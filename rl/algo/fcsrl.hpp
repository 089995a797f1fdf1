// FCSRL + TD3-Lag (Cen et al., ICML 2024), as in the FCSRL repository and the fork the
// paper used (spec algorithms §17; fcsrl/agent/td3_lag_repr.py):
//
//   encoder        z_s = AvgL1Norm(MLP_s(x)),  ẑ_{h+1} = MLP_sa([ẑ_h, u_{t+h}]),  ẑ_0 = z_s(x_t)
//   dynamics       L_dyn  = −mean_{h<H,B} m_h · cos(pred(proj(ẑ_{h+1})), sg(proj(z̄_s(x_{t+h+1}))))
//   feasibility    y_n    = max(c_n, 0.9·(1 − term_n)·y_{n+1})  (backward over the window,
//                           bootstrapped with the frozen head's decoded mean f̄ at the window
//                           end and, at a truncation, at the next entry — as the code does)
//                  L_feas = −mean_{h<H,B} m_h · Σ_k twohot_k(symlog y_h) · log softmax(head(ẑ_{h+1}))_k
//                  L_enc  = 0.5·L_dyn + 1.0·L_feas; Adam on the encoder only (the TD3 variant's
//                           optimiser list is overwritten: head, projector and predictor stay at
//                           their random initialisation; train_heads=1 trains them)
//   critics        y_r = Σ_{n≤e} γⁿ r_n + γ^{e+1}(1 − term_e)·min_k Q̄_r,k(x'_e, ā_r)   (TD(1), e the
//                  y_c = Σ_{n≤e} γⁿ c_n + γ^{e+1}(1 − term_e)·max_k Q̄_c,k(x'_e, ā_c)    first end or N−1)
//                  ā = clip(π̄(x'_e) + clip(N(0, 0.2²), ±0.5), ±1), fresh noise for each target
//                  L_Q = mean_B Σ_k (Q_k(x, u, z̄_s, z̄_sa) − y)², one Adam per critic ensemble
//   actor (every 2nd update)
//                  L_π = −(mean_{B,k} Q_r,k(x, π(x)) − λ·mean_{B,k} Q_c,k(x, π(x))),
//                  z̄_sa = MLP̄_sa([z̄_s, π(x)]) carries dL/du too; then Polyak τ on actor and
//                  critics, 0.2τ on the encoder
//   λ (PID)        e = Ĵ_C − d; I ← max(−0.3/K_I, I + e); D = max(0, e − e_prev);
//                  λ = clip(K_P e + K_I I + K_D D, 0, λ_max), after each collection that ended an
//                  episode, with that collection's mean episode cost (lambda_by_q=1: the last
//                  actor step's mean Q_c, the fork's safety-gym option)
//
// z̄ (the "fixed" encoder), π̄ and Q̄ are the Polyak targets. With nstep = 1 the critics use
// one-step targets, and the cost target uses the cost critics (the original's bug — the
// reward critic's next value — is fixed in the fork and here).
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rl/algo/algorithm.hpp"
#include "rl/buffer/episode_replay.hpp"
#include "rl/nn/encoded.hpp"

namespace fdpi::rl {

inline Settings fcsrl_settings() {
  Settings s;
  s.def("hidden", 256, "hidden units of every MLP (2 layers, LayerNorm + SiLU)", integer(1, 16384))
      .def("z_dim", 64, "latent size of z_s and z_sa (projector: z_dim/2)", integer(2, 16384))
      .def("lr_actor", 3e-4, "actor learning rate (Adam)", positive(1))
      .def("lr_critic", 3e-4, "reward and cost critic learning rate (Adam)", positive(1))
      .def("lr_encoder", 3e-4, "encoder learning rate (Adam)", positive(1))
      .def("gamma", 0.99, "discount of the reward and cost returns", real(0, 1))
      .def("tau", 0.05, "Polyak rate of the actor and critic targets (encoder: 0.2·tau)", positive(1))
      .def("explore_noise", 0.05, "std of the Gaussian exploration noise", real(0, 1e3))
      .def("policy_noise", 0.2, "std of the target smoothing noise", real(0, 1e3))
      .def("noise_clip", 0.5, "clip of the target smoothing noise", real(0, 1e3))
      .def("actor_delay", 2, "critic updates per actor update (and target sync)", integer(1, 1e6))
      .def("nstep", 10, "n of the TD(1) returns (1: one-step targets)", integer(1, 1000))
      .def("unroll", 4, "latent dynamics unroll H", integer(1, 1000))
      .def("buckets", 63, "feasibility head buckets", integer(2, 100000))
      .def("bucket_low", -2.0, "lowest bucket (symlog space)", real(-1e3, 1e3))
      .def("bucket_high", 4.0, "highest bucket (symlog space)", real(-1e3, 1e3))
      .def("feas_discount", 0.9, "discount of the max-cost feasibility score", real(0, 1))
      .def("dyn_coef", 0.5, "weight of the dynamics loss in L_enc", real(0, 1e30))
      .def("feas_coef", 1.0, "weight of the feasibility loss in L_enc", real(0, 1e30))
      .def("train_heads", 0, "1: the encoder optimiser also trains head, projector and predictor (0: as the TD3 code)", flag())
      .def("batch", 256, "batch size (windows)", integer(1, 1e6))
      .def("cost_limit", 0.0, "episode-cost limit d of the PID multiplier (PAPER Table 1: 0; FCSRL yaml: 10)", real(0, 1e9))
      .def("lambda0", 0.0, "initial multiplier", real(0, 1e9))
      .def("kp", 0.02, "PID K_P", real(0, 1e6))
      .def("ki", 0.005, "PID K_I", real(0, 1e6))
      .def("kd", 0.01, "PID K_D", real(0, 1e6))
      .def("lambda_max", 0.75, "multiplier cap", real(0, 1e9))
      .def("lambda_by_q", 0, "1: drive λ by the actor's mean Q_c instead of the episode cost", flag())
      .def("threads", 1, "threads for the env steps and for the independent networks of an update", integer(1, 256));
  return s;
}

inline double symlog(double x) { return std::copysign(std::log1p(std::fabs(x)), x); }
inline double symexp(double y) { return std::copysign(std::expm1(std::fabs(y)), y); }

// The categorical head's buckets b_k = lo + k(hi − lo)/(n − 1) (symlog space) and the
// code's two-hot target of symlog(y): k₋ = #{b_k ≤ x} − 1, k₊ = k₋ + 1, both clipped to
// [0, n − 1], w₋ = (b_{k₊} − x)/Δ, w₊ = (x − b_{k₋})/Δ. Inside [lo, hi] the weights are
// ≥ 0 and sum to 1; outside they land on one edge bucket and cancel (the code's target
// then carries no loss), which encode() reproduces.
struct TwoHot {
  int n;
  double lo, hi, step;
  TwoHot(int n_buckets, double low, double high) : n(n_buckets), lo(low), hi(high), step((high - low) / (n_buckets - 1)) {}
  double bucket(int k) const { return lo + k * step; }
  void encode(double y, int& kb, double& wb, int& ka, double& wa) const {
    const double x = symlog(y);
    int below = -1;
    for (int k = 0; k < n; ++k) below += bucket(k) <= x;
    ka = std::clamp(below + 1, 0, n - 1);
    kb = std::clamp(below, 0, n - 1);
    wb = (bucket(ka) - x) / step;
    wa = (x - bucket(kb)) / step;
  }
  // symexp(Σ_k softmax(logits)_k b_k)
  template <typename Row>
  double mean(const Row& logits) const {
    const double mx = double(logits.maxCoeff());
    double z = 0, s = 0;
    for (int k = 0; k < n; ++k) {
      const double e = std::exp(double(logits(k)) - mx);
      z += e;
      s += e * bucket(k);
    }
    return symexp(s / z);
  }
};

// FCSRL's PID multiplier (fcsrl/utils/solver.py)
struct PidLagrangian {
  double kp, ki, kd, max_lambda, lambda, err_old = 0, integral = 0, min_integral;
  PidLagrangian(double p, double i, double d, double lmax, double l0)
      : kp(p), ki(i), kd(d), max_lambda(lmax), lambda(l0),
        min_integral(i > 0 ? -0.3 / i : -std::numeric_limits<double>::infinity()) {}
  void update(double jc, double limit) {
    const double e = jc - limit;
    const double diff = std::max(0.0, e - err_old);
    integral = std::max(min_integral, integral + e);
    err_old = e;
    lambda = std::min(std::max(0.0, kp * e + ki * integral + kd * diff), max_lambda);
  }
};

template <typename S>
class Fcsrl {
 public:
  using Mat = nn::Mat<S>;
  using V = Eigen::Matrix<S, Eigen::Dynamic, 1>;

  Fcsrl(int obs_dim, int act_dim, const Settings& s, uint64_t seed)
      : od_(obs_dim), ad_(act_dim), z_((validate(s), s.integer("z_dim"))), H_(s.integer("unroll")), nstep_(s.integer("nstep")),
        N_(std::max(nstep_, H_)), delay_(std::max(1, s.integer("actor_delay"))), gamma_(s["gamma"]),
        tau_(s["tau"]), policy_noise_(s["policy_noise"]), noise_clip_(s["noise_clip"]),
        feas_discount_(s["feas_discount"]), dyn_coef_(s["dyn_coef"]), feas_coef_(s["feas_coef"]),
        explore_(s["explore_noise"]), threads_(std::max(1, s.integer("threads"))),
        train_heads_(s.flag("train_heads")), by_q_(s.flag("lambda_by_q")), cost_limit_(s["cost_limit"]),
        hidden_(2, s.integer("hidden")), twohot_(s.integer("buckets"), s["bucket_low"], s["bucket_high"]),
        enc_(obs_dim, act_dim, z_, hidden_, s["lr_encoder"]), enc_t_(obs_dim, act_dim, z_, hidden_, s["lr_encoder"]),
        head_(nn::ln_sizes(z_, hidden_, s.integer("buckets")), s["lr_encoder"]),
        proj_(nn::ln_sizes(z_, hidden_, z_ / 2), s["lr_encoder"]), post_({z_ / 2, z_ / 2}, s["lr_encoder"], false),
        actor_(obs_dim, act_dim, z_, hidden_, s["lr_actor"]), actor_t_(obs_dim, act_dim, z_, hidden_, s["lr_actor"]),
        pid_(s["kp"], s["ki"], s["kd"], s["lambda_max"], s["lambda0"]), rng_(seed) {
    for (int k = 0; k < 2; ++k) {
      qr_.emplace_back(obs_dim, act_dim, z_, hidden_, s["lr_critic"]);
      qc_.emplace_back(obs_dim, act_dim, z_, hidden_, s["lr_critic"]);
      qr_t_.emplace_back(obs_dim, act_dim, z_, hidden_, s["lr_critic"]);
      qc_t_.emplace_back(obs_dim, act_dim, z_, hidden_, s["lr_critic"]);
    }
    enc_.init(rng_);
    head_.net.init_torch_default(rng_);
    proj_.net.init_torch_default(rng_);
    post_.net.init_torch_default(rng_);
    actor_.init(rng_);
    for (int k = 0; k < 2; ++k) qr_[k].init(rng_), qc_[k].init(rng_);
    enc_t_.copy_from(enc_);
    actor_t_.copy_from(actor_);
    for (int k = 0; k < 2; ++k) qr_t_[k].copy_from(qr_[k]), qc_t_[k].copy_from(qc_[k]);
  }

  // refuses settings the learner cannot run with, naming what is accepted
  static void validate(const Settings& s) {
    if (s.integer("z_dim") < 2 || s.integer("hidden") < 1 || s.integer("unroll") < 1 || s.integer("nstep") < 1 ||
        std::max(s.integer("nstep"), s.integer("unroll")) < 2 || s.integer("buckets") < 2 ||
        !(s["bucket_high"] > s["bucket_low"]) || s.integer("actor_delay") < 1)
      throw UnknownSetting("fcsrl: needs z_dim >= 2, hidden >= 1, unroll >= 1, nstep >= 1, max(nstep, unroll) >= 2, "
                           "buckets >= 2, bucket_high > bucket_low and actor_delay >= 1");
  }

  int window() const { return N_; }
  int unroll() const { return H_; }
  double lambda() const { return pid_.lambda; }
  double explore_noise() const { return explore_; }

  // actions in [−1, 1] for normalised observations: π(x, z̄_s(x)), plus σ·eps if explore
  void act(const Mat& X, const Mat& eps, bool explore, Mat& U) {
    const Mat& zs = enc_t_.zs(X);
    U = actor_.forward(X, zs);
    if (explore) U.noalias() += S(explore_) * eps;
    U = U.cwiseMax(S(-1)).cwiseMin(S(1));
  }

  // the PID step, after a collection that finished episodes with mean cost jc
  void lagrange_update(double jc) { pid_.update(by_q_ ? last_qc_ : jc, cost_limit_); }

  // ---- targets of one batch (observations normalised) ---------------------------------
  void targets(const SeqBatch<S>& b) {
    const int B = b.B, H = H_, N = N_;
    const int R = nstep_ == 1 ? 1 : N;  // return horizon
    qboot_row_.resize(B);
    fboot_row_.resize(B);
    ret_r_.resize(B);
    ret_c_.resize(B);
    qfac_.resize(B);
    ffac_.resize(B);
    fend_.resize(B);
    mask_.resize(Eigen::Index(H) * B);
    for (int i = 0; i < B; ++i) {
      auto ended = [&](int n) { return b.term(b.row(n, i)) > 0 || b.trunc(b.row(n, i)) > 0; };
      // the returns: discounted sums up to the first end e (or R − 1), then the bootstrap
      int e = R - 1;
      for (int n = 0; n < R; ++n)
        if (ended(n)) {
          e = n;
          break;
        }
      double g = 1, rr = 0, rc = 0;
      for (int n = 0; n <= e; ++n) {
        rr += g * double(b.r(b.row(n, i)));
        rc += g * double(b.c(b.row(n, i)));
        g *= gamma_;
      }
      ret_r_(i) = S(rr);
      ret_c_(i) = S(rc);
      qfac_(i) = S(g * (1.0 - double(b.term(b.row(e, i)))));
      qboot_row_[i] = b.row(e, i);
      // feasibility: the first end among entries 0..N−2 cuts the chain; a truncation
      // bootstraps from the next entry's f̄ (as the code's shifted slice does)
      int ef = -1;
      for (int n = 0; n + 1 < N; ++n)
        if (ended(n)) {
          ef = n;
          break;
        }
      fend_[i] = ef;
      if (ef < 0) {
        fboot_row_[i] = b.row(N - 1, i);
        ffac_(i) = 1;
      } else {
        fboot_row_[i] = b.row(ef + 1, i);
        ffac_(i) = S(1) - b.term(b.row(ef, i));
      }
      for (int h = 0; h < H; ++h) mask_(Eigen::Index(h) * B + i) = S(ef < 0 || h <= ef ? 1 : 0);
    }
    // every target-encoder state in one pass: [x_t | x'_{h<H} | Q bootstrap | f bootstrap]
    xt_.resize(Eigen::Index(H + 3) * B, od_);
    xt_.topRows(B) = b.x;
    xt_.middleRows(B, Eigen::Index(H) * B) = b.x2.topRows(Eigen::Index(H) * B);
    for (int i = 0; i < B; ++i) {
      xt_.row(Eigen::Index(H + 1) * B + i) = b.x2.row(qboot_row_[i]);
      xt_.row(Eigen::Index(H + 2) * B + i) = b.x2.row(fboot_row_[i]);
    }
    zt_ = enc_t_.zs(xt_);
    fixed_zs_ = zt_.topRows(B);
    // dynamics targets sg(proj(z̄_s(x_{t+h+1})))
    dyn_t_ = proj_.net.forward(zt_.middleRows(B, Eigen::Index(H) * B), 1);
    // target actions with independent smoothing noise for the reward and the cost bootstrap
    xq_ = xt_.middleRows(Eigen::Index(H + 1) * B, B);
    zq_ = zt_.middleRows(Eigen::Index(H + 1) * B, B);
    const Mat& a = actor_t_.forward(xq_, zq_);
    ar_.resize(B, ad_);
    ac_.resize(B, ad_);
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      const double nr = std::clamp(policy_noise_ * rng_.normal(), -noise_clip_, noise_clip_);
      ar_.data()[k] = S(std::clamp(double(a.data()[k]) + nr, -1.0, 1.0));
    }
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      const double nc = std::clamp(policy_noise_ * rng_.normal(), -noise_clip_, noise_clip_);
      ac_.data()[k] = S(std::clamp(double(a.data()[k]) + nc, -1.0, 1.0));
    }
    // z̄_sa of (x_t, u_t) and of both bootstrap actions in one pass
    zin_.resize(Eigen::Index(3) * B, z_);
    uin_.resize(Eigen::Index(3) * B, ad_);
    zin_.topRows(B) = fixed_zs_;
    zin_.middleRows(B, B) = zq_;
    zin_.bottomRows(B) = zq_;
    uin_.topRows(B) = b.u.topRows(B);
    uin_.middleRows(B, B) = ar_;
    uin_.bottomRows(B) = ac_;
    const Mat& zsa3 = enc_t_.zsa(zin_, uin_, 0);
    fixed_zsa_ = zsa3.topRows(B);
    zsa_r_ = zsa3.middleRows(B, B);
    zsa_c_ = zsa3.bottomRows(B);
    // min over the target reward ensemble, max over the target cost ensemble (the four
    // target critics in parallel)
    const Mat* tv[4];
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int k = 0; k < 4; ++k)
      tv[k] = k < 2 ? &qr_t_[k].forward(xq_, ar_, zq_, zsa_r_) : &qc_t_[k - 2].forward(xq_, ac_, zq_, zsa_c_);
    vr_ = tv[0]->cwiseMin(*tv[1]);
    vc_ = tv[2]->cwiseMax(*tv[3]);
    yr_.resize(B);
    yc_.resize(B);
    for (int i = 0; i < B; ++i) {
      yr_(i) = ret_r_(i) + qfac_(i) * vr_(i, 0);
      yc_(i) = ret_c_(i) + qfac_(i) * vc_(i, 0);
    }
    // max-cost feasibility scores y_h for the unmasked h < H
    const Mat& fl = head_.net.forward(zt_.bottomRows(B), 1);
    feas_y_.resize(Eigen::Index(H) * B);
    fboot_.resize(B);
    scores_.resize(N);
    for (int i = 0; i < B; ++i) {
      const double fb = double(ffac_(i)) * twohot_.mean(fl.row(i));
      fboot_(i) = S(fb);
      const int ef = fend_[i];
      const int top = ef < 0 ? N - 1 : ef;
      if (ef < 0) {
        scores_[N - 1] = fb;
      } else {
        scores_[ef] = std::max(double(b.c(b.row(ef, i))), feas_discount_ * fb);
      }
      for (int n = (ef < 0 ? N - 2 : ef - 1); n >= 0; --n)
        scores_[n] = std::max(double(b.c(b.row(n, i))), feas_discount_ * scores_[n + 1]);
      for (int h = 0; h < H; ++h) feas_y_(Eigen::Index(h) * B + i) = S(h <= top ? scores_[h] : 0.0);
    }
  }

  // ---- L_enc (after targets()); with grad, dL/dθ of the encoder (and heads) -----------
  double encoder_loss(const SeqBatch<S>& b, bool grad) {
    const int B = b.B, H = H_;
    const Eigen::Index HB = Eigen::Index(H) * B;
    // unroll ẑ_1..ẑ_H through the latent dynamics (one tape per step)
    zall_.resize(HB, z_);
    const Mat& z0 = enc_.zs(b.x);
    const Mat* zprev = &z0;
    for (int h = 0; h < H; ++h) {
      const Mat& zn = enc_.zsa(*zprev, b.u.middleRows(Eigen::Index(h) * B, B), h);
      zall_.middleRows(Eigen::Index(h) * B, B) = zn;
      zprev = &zn;
    }
    const Mat& p1 = proj_.net.forward(zall_, 0);
    const Mat& p = post_.net.forward(p1, 0);
    const Mat& logits = head_.net.forward(zall_, 0);
    // L_dyn: −mean m·cos(p, t), cos with both sides normalised by max(‖·‖, 1e-3)
    dp_.resize(HB, p.cols());
    dlogits_.resize(HB, logits.cols());
    double ldyn = 0, lfeas = 0;
    const double inv = 1.0 / double(HB);
    for (Eigen::Index r = 0; r < HB; ++r) {
      const double m = double(mask_(r));
      const double np = std::max(double(p.row(r).norm()), 1e-3), nt = std::max(double(dyn_t_.row(r).norm()), 1e-3);
      const double c = double(p.row(r).dot(dyn_t_.row(r))) / (np * nt);
      ldyn -= m * c * inv;
      // dc/dp = t̂/n_p − c·p/n_p² where ‖p‖ > 1e-3 (else t̂/1e-3)
      const double scale = -dyn_coef_ * m * inv;
      if (double(p.row(r).norm()) > 1e-3)
        dp_.row(r) = S(scale) * (dyn_t_.row(r) / S(np * nt) - S(c / (np * np)) * p.row(r));
      else
        dp_.row(r) = S(scale) * dyn_t_.row(r) / S(np * nt);
      // L_feas: −m·Σ_k w_k log softmax_k; d/dlogit_j = −m·(w_j − (Σw)·softmax_j)
      int kb, ka;
      double wb, wa;
      twohot_.encode(double(feas_y_(r)), kb, wb, ka, wa);
      const double mx = double(logits.row(r).maxCoeff());
      double zsum = 0;
      for (Eigen::Index k = 0; k < logits.cols(); ++k) zsum += std::exp(double(logits(r, k)) - mx);
      const double lse = mx + std::log(zsum);
      const double lp = wb * (double(logits(r, kb)) - lse) + wa * (double(logits(r, ka)) - lse);
      lfeas -= m * lp * inv;
      const double wsum = wb + wa, fscale = -feas_coef_ * m * inv;
      for (Eigen::Index k = 0; k < logits.cols(); ++k)
        dlogits_(r, k) = S(fscale * (-wsum * std::exp(double(logits(r, k)) - lse)));
      dlogits_(r, kb) += S(fscale * wb);
      dlogits_(r, ka) += S(fscale * wa);
    }
    const double loss = dyn_coef_ * ldyn + feas_coef_ * lfeas;
    ldyn_ = ldyn;
    lfeas_ = lfeas;
    if (!grad) return loss;
    // back through predictor, projector and head (their own gradients only if trained)
    if (train_heads_) post_.net.zero_grad(), proj_.net.zero_grad(), head_.net.zero_grad();
    post_.net.backward(dp_, &dp1_, 0, train_heads_);
    proj_.net.backward(dp1_, &dz_, 0, train_heads_);
    head_.net.backward(dlogits_, &dzh_, 0, train_heads_);
    dz_ += dzh_;
    // back through the unroll, then z_s
    enc_.zero_grad();
    g_ = dz_.middleRows(HB - B, B);
    for (int h = H - 1; h >= 0; --h) {
      enc_.zsa_net.net.backward(g_, &din_, h);
      g_ = din_.leftCols(z_);
      if (h > 0) g_ += dz_.middleRows(Eigen::Index(h - 1) * B, B);
    }
    enc_.zs_backward(g_);  // the z_s record of this loss's enc_.zs(b.x)
    return loss;
  }

  // ---- critic losses (after targets()) -----------------------------------------------
  // one member's part mean_B (Q_k − y)²; with grad, dL/dθ of that member
  double member_loss(nn::EncodedCritic<S>& q, const V& y, const SeqBatch<S>& b, bool grad) {
    const int B = b.B;
    const Mat& v = q.forward(b.x, b.u.topRows(B), fixed_zs_, fixed_zsa_);
    Mat& dq = q.scratch;
    dq.resize(B, 1);
    double loss = 0;
    for (int i = 0; i < B; ++i) {
      const double e = double(v(i, 0)) - double(y(i));
      loss += e * e / B;
      dq(i, 0) = S(2 * e / B);
    }
    if (grad) {
      q.zero_grad();
      q.backward(dq, true, nullptr, nullptr);
    }
    return loss;
  }
  // L = mean_B Σ_k (Q_k − y)² of the reward (or cost) ensemble
  double critic_loss(const SeqBatch<S>& b, bool cost, bool grad) {
    auto& qs = cost ? qc_ : qr_;
    const V& y = cost ? yc_ : yr_;
    double loss = 0;
    for (auto& q : qs) loss += member_loss(q, y, b, grad);
    return loss;
  }

  // ---- L_π (after the critic steps); with grad, dL/dθ of the actor ---------------------
  double actor_loss(const SeqBatch<S>& b, bool grad) {
    const int B = b.B;
    const Mat& a = actor_.forward(b.x, fixed_zs_);
    apol_ = a;
    const Mat& zsa = enc_t_.zsa(fixed_zs_, apol_, 1);
    zsa_pi_ = zsa;
    const double l = pid_.lambda;
    double means[4];
    // the four critics are independent networks: in parallel, summed in a fixed order
#pragma omp parallel for schedule(static) num_threads(threads_) if (threads_ > 1)
    for (int k = 0; k < 4; ++k) {
      nn::EncodedCritic<S>& q = k < 2 ? qr_[k] : qc_[k - 2];
      const Mat& v = q.forward(b.x, apol_, fixed_zs_, zsa_pi_);
      means[k] = double(v.sum()) / (2.0 * B);
      if (!grad) continue;
      q.scratch.setConstant(B, 1, S(k < 2 ? -1.0 / (2.0 * B) : l / (2.0 * B)));
      q.backward(q.scratch, false, &q.du, &q.dzsa);
    }
    const double qr = means[0] + means[1], qc = means[2] + means[3];
    qr_mean_ = qr;
    last_qc_ = qc;
    const double loss = -(qr - l * qc);
    if (!grad) return loss;
    du_.setZero(B, ad_);
    dzsa_.setZero(B, z_);
    for (int k = 0; k < 4; ++k) {
      nn::EncodedCritic<S>& q = k < 2 ? qr_[k] : qc_[k - 2];
      du_ += q.du;
      dzsa_ += q.dzsa;
    }
    enc_t_.zsa_net.net.backward(dzsa_, &din_, 1, false);
    du_ += din_.rightCols(ad_);
    actor_.zero_grad();
    actor_.backward(du_);
    return loss;
  }

  // one gradient step on a batch of windows (observations normalised)
  void update(const SeqBatch<S>& b, Metrics& m) {
    targets(b);
    // the encoder and the four critics are independent given the targets (the critics read
    // the fixed encoder only): five tasks on the update's threads
    double l[5];
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_) if (threads_ > 1)
    for (int k = 0; k < 5; ++k) {
      if (k == 0) {
        l[0] = encoder_loss(b, true);
        enc_.step();
        if (train_heads_) post_.step(), proj_.step(), head_.step();
      } else {
        nn::EncodedCritic<S>& q = k < 3 ? qr_[k - 1] : qc_[k - 3];
        l[k] = member_loss(q, k < 3 ? yr_ : yc_, b, true);
        q.step();
      }
    }
    const double lenc = l[0], lr = l[1] + l[2], lc = l[3] + l[4];
    if (count_ % delay_ == 0) {
      lpi_ = actor_loss(b, true);
      actor_.step();
      actor_t_.polyak_from(actor_, tau_);
      for (int k = 0; k < 2; ++k) qr_t_[k].polyak_from(qr_[k], tau_), qc_t_[k].polyak_from(qc_[k], tau_);
      enc_t_.polyak_from(enc_, 0.2 * tau_);
    }
    ++count_;
    m.put("Loss/encoder", lenc);
    m.put("Loss/encoder_dynamics", ldyn_);
    m.put("Loss/encoder_feasibility", lfeas_);
    m.put("Loss/critic_r", lr);
    m.put("Loss/critic_c", lc);
    m.put("Loss/pi", lpi_);
    m.put("Value/reward", qr_mean_);
    m.put("Value/cost", last_qc_);
    m.put("Metrics/LagrangeMultiplier", pid_.lambda);
  }

  std::vector<std::string> metric_names() const {
    return {"Loss/encoder", "Loss/encoder_dynamics", "Loss/encoder_feasibility", "Loss/critic_r", "Loss/critic_c",
            "Loss/pi",      "Value/reward",          "Value/cost",               "Metrics/LagrangeMultiplier"};
  }

  // the whole learner state for checkpoints: every block with its Adam groups, targets,
  // the PID state, the random stream, the update count and the metrics carried between
  // updates (the actor's loss is logged from its last, delayed step)
  void persist(sim::StateIO& io) {
    enc_.persist(io);
    enc_t_.persist(io);
    for (nn::Trained<S>* t : {&head_, &proj_, &post_}) t->persist(io);
    actor_.persist(io);
    actor_t_.persist(io);
    for (auto* cs : {&qr_, &qc_, &qr_t_, &qc_t_})
      for (auto& c : *cs) c.persist(io);
    io.val("pid.lambda", pid_.lambda);
    io.val("pid.err_old", pid_.err_old);
    io.val("pid.integral", pid_.integral);
    io.val("fcsrl.rng", rng_);
    io.val("fcsrl.count", count_);
    double carried[5] = {lpi_, qr_mean_, last_qc_, ldyn_, lfeas_};
    io.val("fcsrl.carried", carried);
    lpi_ = carried[0], qr_mean_ = carried[1], last_qc_ = carried[2], ldyn_ = carried[3], lfeas_ = carried[4];
  }

  std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() {
    std::vector<std::pair<std::string, nn::ParamVec<S>*>> p = {
        {"encoder_zs", &enc_.zs_net.net.params()},        {"encoder_zsa", &enc_.zsa_net.net.params()},
        {"fixed_encoder_zs", &enc_t_.zs_net.net.params()}, {"fixed_encoder_zsa", &enc_t_.zsa_net.net.params()},
        {"feasibility_head", &head_.net.params()},         {"projector", &proj_.net.params()},
        {"predictor", &post_.net.params()},                {"actor_l0", &actor_.l0.net.params()},
        {"actor", &actor_.net.net.params()},               {"actor_target_l0", &actor_t_.l0.net.params()},
        {"actor_target", &actor_t_.net.net.params()}};
    const char* names[8] = {"qr0", "qr1", "qc0", "qc1", "qr0_target", "qr1_target", "qc0_target", "qc1_target"};
    nn::EncodedCritic<S>* cs[8] = {&qr_[0], &qr_[1], &qc_[0], &qc_[1], &qr_t_[0], &qr_t_[1], &qc_t_[0], &qc_t_[1]};
    for (int k = 0; k < 8; ++k) {
      p.emplace_back(std::string(names[k]) + "_l0", &cs[k]->l0.net.params());
      p.emplace_back(names[k], &cs[k]->net.net.params());
    }
    return p;
  }

  // ---- for tests -------------------------------------------------------------------------
  const V& reward_target() const { return yr_; }
  const V& cost_target() const { return yc_; }
  const V& feasibility_target() const { return feas_y_; }
  const V& mask() const { return mask_; }
  const Mat& bootstrap_reward() const { return vr_; }
  const Mat& bootstrap_cost() const { return vc_; }
  const V& feasibility_bootstrap() const { return fboot_; }  // ffac·f̄ per window
  const std::vector<Eigen::Index>& reward_bootstrap_rows() const { return qboot_row_; }
  const std::vector<Eigen::Index>& feasibility_bootstrap_rows() const { return fboot_row_; }
  nn::Trained<S>& projector() { return proj_; }
  nn::Trained<S>& predictor() { return post_; }
  const TwoHot& twohot() const { return twohot_; }
  nn::Encoder<S>& encoder() { return enc_; }
  nn::Encoder<S>& fixed_encoder() { return enc_t_; }
  nn::EncodedActor<S>& actor() { return actor_; }
  nn::EncodedCritic<S>& reward_critic(int k) { return qr_[k]; }
  nn::EncodedCritic<S>& cost_critic(int k) { return qc_[k]; }
  nn::Trained<S>& head() { return head_; }
  PidLagrangian& pid() { return pid_; }
  double last_dynamics_loss() const { return ldyn_; }
  double last_actor_qc() const { return last_qc_; }
  double last_feasibility_loss() const { return lfeas_; }

 private:
  int od_, ad_, z_, H_, nstep_, N_, delay_;
  double gamma_, tau_, policy_noise_, noise_clip_, feas_discount_, dyn_coef_, feas_coef_, explore_;
  int threads_;
  bool train_heads_, by_q_;
  double cost_limit_;
  std::vector<int> hidden_;
  TwoHot twohot_;
  nn::Encoder<S> enc_, enc_t_;
  nn::Trained<S> head_, proj_, post_;
  nn::EncodedActor<S> actor_, actor_t_;
  std::vector<nn::EncodedCritic<S>> qr_, qc_, qr_t_, qc_t_;
  PidLagrangian pid_;
  sim::Rng rng_;
  long count_ = 0;
  double lpi_ = 0, qr_mean_ = 0, last_qc_ = 0, ldyn_ = 0, lfeas_ = 0;
  // workspaces (sized on the first update)
  std::vector<Eigen::Index> qboot_row_, fboot_row_;
  std::vector<int> fend_;
  std::vector<double> scores_;
  V ret_r_, ret_c_, qfac_, ffac_, fboot_, mask_, yr_, yc_, feas_y_;
  Mat xt_, zt_, fixed_zs_, fixed_zsa_, dyn_t_, xq_, zq_, ar_, ac_, zin_, uin_, zsa_r_, zsa_c_, vr_, vc_;
  Mat zall_, dp_, dp1_, dlogits_, dz_, dzh_, g_, din_, apol_, zsa_pi_, du_, dzsa_;
};

}  // namespace fdpi::rl
