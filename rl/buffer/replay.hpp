// Replay buffer (ring, default capacity 2e6) of (x, u, x', r, c, terminated, L_p, L_d),
// sampled uniformly from its own random stream. Storage is allocated once.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include <cstring>

#include "rl/buffer/record_ring.hpp"
#include "rl/nn/mlp.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::rl {

template <typename S>
struct Batch {
  nn::Mat<S> x, u, x2;                        // batch × obs, batch × act, batch × obs
  Eigen::Matrix<S, Eigen::Dynamic, 1> r, c, d, lp, ld;  // reward, cost, terminated, log-weights
  Eigen::Matrix<S, Eigen::Dynamic, 1> dual;             // 1 where the dual policy acted
  // 1 where x is cost-free and far from every hazard (set by the trainer; diagnostics only)
  Eigen::Matrix<S, Eigen::Dynamic, 1> far;
  void resize(int n, int obs, int act) {
    x.resize(n, obs);
    u.resize(n, act);
    x2.resize(n, obs);
    r.resize(n);
    c.resize(n);
    d.resize(n);
    lp.resize(n);
    ld.resize(n);
    dual.resize(n);
    far.setZero(n);
  }
  int size() const { return int(x.rows()); }
};

class ReplayBuffer final : public RecordRing {
 public:
  ReplayBuffer(size_t capacity, int obs_dim, int act_dim, uint64_t seed)
      : cap_(capacity), obs_(obs_dim), act_(act_dim), rng_(seed),
        x_(capacity * obs_dim), x2_(capacity * obs_dim), u_(capacity * act_dim), r_(capacity), c_(capacity),
        d_(capacity), lp_(capacity), ld_(capacity) {}

  void add(const float* x, const float* u, const float* x2, float r, float c, bool terminated, float lp,
           float ld, bool from_dual = false) {
    const size_t i = next_;
    std::copy(x, x + obs_, &x_[i * obs_]);
    std::copy(x2, x2 + obs_, &x2_[i * obs_]);
    std::copy(u, u + act_, &u_[i * act_]);
    r_[i] = r;
    c_[i] = c;
    d_[i] = terminated ? 1.f : 0.f;
    lp_[i] = lp;
    ld_[i] = ld;
    dual_[i] = from_dual;
    violations_ += c > 0 ? 1 : 0;
    if (size_ == cap_) violations_ -= old_cost_[i];
    old_cost_[i] = c > 0 ? 1 : 0;
    next_ = (next_ + 1) % cap_;
    if (size_ < cap_) ++size_;
    ++written_;
  }

  size_t size() const { return size_; }
  // restart the sampling stream (the instruments draw the same batches for each variant)
  void reseed(uint64_t seed) { rng_.seed(seed); }

  // checkpoints: counters and the sampling stream here, the records through RecordRing
  void persist(sim::StateIO& io) {
    io.val("replay.rng", rng_);
    io.val("replay.next", next_);
    io.val("replay.size", size_);
    io.val("replay.violations", violations_);
    io.val("replay.written", written_);
  }
  size_t capacity() const override { return cap_; }
  uint64_t written() const override { return written_; }
  size_t record_bytes() const override { return sizeof(float) * (2 * size_t(obs_) + act_ + 5) + 1; }
  void pack(size_t i, char* out) const override {
    RecordWriter w{out};
    w.put(&x_[i * obs_], obs_);
    w.put(&x2_[i * obs_], obs_);
    w.put(&u_[i * act_], act_);
    for (const std::vector<float>* v : {&r_, &c_, &d_, &lp_, &ld_}) w.put(&(*v)[i], 1);
    w.put(&dual_[i], 1);
  }
  void unpack(size_t i, const char* in) override {
    RecordReader r{in};
    r.get(&x_[i * obs_], obs_);
    r.get(&x2_[i * obs_], obs_);
    r.get(&u_[i * act_], act_);
    for (std::vector<float>* v : {&r_, &c_, &d_, &lp_, &ld_}) r.get(&(*v)[i], 1);
    r.get(&dual_[i], 1);
    old_cost_[i] = c_[i] > 0 ? 1 : 0;
  }
  // compact form: u, L_p, L_d and the dual flag (x, x', r, c and terminated come from the envs)
  size_t compact_bytes() const override { return sizeof(float) * (size_t(act_) + 2) + 1; }
  void pack_compact(size_t i, char* out) const override {
    RecordWriter w{out};
    w.put(&u_[i * act_], act_);
    w.put(&lp_[i], 1);
    w.put(&ld_[i], 1);
    w.put(&dual_[i], 1);
  }
  // share of stored transitions with c > 0 (the paper's Figure 3 quantity)
  double violation_share() const { return size_ ? double(violations_) / double(size_) : 0.0; }

  template <typename S>
  void sample(int n, Batch<S>& b) {
    b.resize(n, obs_, act_);
    for (int k = 0; k < n; ++k) copy_to(size_t(rng_.below(size_)), k, b);
  }
  // n records drawn uniformly from the `recent` newest ones (the instruments' recency check)
  template <typename S>
  void sample_recent(int n, size_t recent, Batch<S>& b) {
    recent = std::min(recent, size_);
    b.resize(recent == 0 ? 0 : n, obs_, act_);  // nothing stored: an empty batch
    if (recent == 0) return;
    for (int k = 0; k < n; ++k) copy_to((next_ + cap_ - 1 - size_t(rng_.below(recent))) % cap_, k, b);
  }
  // n records drawn uniformly from all but the `skip` newest (the instruments' held-out
  // check: fit on the older records, score on the newest); an empty batch if none are left
  template <typename S>
  void sample_old(int n, size_t skip, Batch<S>& b) {
    const size_t old = size_ > skip ? size_ - skip : 0;
    b.resize(old == 0 ? 0 : n, obs_, act_);
    if (old == 0) return;
    const size_t oldest = (next_ + cap_ - size_) % cap_;
    for (int k = 0; k < n; ++k) copy_to((oldest + size_t(rng_.below(old))) % cap_, k, b);
  }

 private:
  template <typename S>
  void copy_to(size_t i, int k, Batch<S>& b) const {
    for (int j = 0; j < obs_; ++j) {
      b.x(k, j) = S(x_[i * obs_ + j]);
      b.x2(k, j) = S(x2_[i * obs_ + j]);
    }
    for (int j = 0; j < act_; ++j) b.u(k, j) = S(u_[i * act_ + j]);
    b.r(k) = S(r_[i]);
    b.c(k) = S(c_[i]);
    b.d(k) = S(d_[i]);
    b.lp(k) = S(lp_[i]);
    b.ld(k) = S(ld_[i]);
    b.dual(k) = S(dual_[i]);
  }
  size_t cap_;
  int obs_, act_;
  sim::Rng rng_;
  std::vector<float> x_, x2_, u_, r_, c_, d_, lp_, ld_;
  std::vector<uint8_t> old_cost_ = std::vector<uint8_t>(cap_, 0), dual_ = std::vector<uint8_t>(cap_, 0);
  size_t next_ = 0, size_ = 0, violations_ = 0;
  uint64_t written_ = 0;
};

}  // namespace fdpi::rl
