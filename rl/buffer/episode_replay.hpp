// FCSRL's replay (spec algorithms §17, fcsrl/data/{collector,replay}.py): each training
// env's transitions wait in a per-env cache until its episode ends, then the whole
// episode is appended to the ring, so the transitions of an episode are contiguous.
// A batch is B windows of N consecutive entries from uniform start indices i,
// (i + n) mod size; the terminate / truncate flags say where a window leaves its episode
// (the newest entry always ends an episode, so a window never runs from the newest data
// into the oldest unannounced). Storage and caches are allocated once.
#pragma once
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <cstring>

#include "rl/buffer/record_ring.hpp"
#include "rl/nn/mlp.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::rl {

// B windows of N transitions, entry (n, b) in row n·B + b; observations raw until the
// trainer normalises them
template <typename S>
struct SeqBatch {
  int B = 0, N = 0;
  nn::Mat<S> x;         // B × obs: the windows' first observations x_t
  nn::Mat<S> u, x2;     // N·B × act, N·B × obs
  Eigen::Matrix<S, Eigen::Dynamic, 1> r, c, term, trunc;  // N·B
  void resize(int b, int n, int obs, int act) {
    B = b;
    N = n;
    x.resize(b, obs);
    u.resize(Eigen::Index(b) * n, act);
    x2.resize(Eigen::Index(b) * n, obs);
    r.resize(Eigen::Index(b) * n);
    c.resize(Eigen::Index(b) * n);
    term.resize(Eigen::Index(b) * n);
    trunc.resize(Eigen::Index(b) * n);
  }
  Eigen::Index row(int n, int b) const { return Eigen::Index(n) * B + b; }
};

class EpisodeReplay final : public RecordRing {
 public:
  // reserve: transitions per cached episode to allocate up front (more are allowed)
  EpisodeReplay(size_t capacity, int obs_dim, int act_dim, int num_envs, size_t reserve, uint64_t seed)
      : cap_(capacity), obs_(obs_dim), act_(act_dim), rng_(seed), x_(capacity * obs_dim), x2_(capacity * obs_dim),
        u_(capacity * act_dim), r_(capacity), c_(capacity), term_(capacity), trunc_(capacity), cache_(num_envs) {
    if (capacity < 1) throw std::invalid_argument("EpisodeReplay: capacity must be >= 1");
    for (auto& e : cache_) e.reserve(reserve, obs_dim, act_dim);
  }

  // one transition of env `env`'s running episode (terminate: no bootstrap; truncate:
  // the episode was cut, bootstrap from x2)
  void add(int env, const float* x, const float* u, const float* x2, float r, float c, bool terminate, bool truncate) {
    Cache& e = cache_[size_t(env)];
    e.x.insert(e.x.end(), x, x + obs_);
    e.x2.insert(e.x2.end(), x2, x2 + obs_);
    e.u.insert(e.u.end(), u, u + act_);
    e.r.push_back(r);
    e.c.push_back(c);
    e.term.push_back(terminate);
    e.trunc.push_back(truncate);
  }

  // env's episode ended: move its transitions into the ring
  void commit(int env) {
    Cache& e = cache_[size_t(env)];
    for (size_t k = 0; k < e.r.size(); ++k) {
      const size_t i = next_;
      std::copy_n(&e.x[k * obs_], obs_, &x_[i * obs_]);
      std::copy_n(&e.x2[k * obs_], obs_, &x2_[i * obs_]);
      std::copy_n(&e.u[k * act_], act_, &u_[i * act_]);
      r_[i] = e.r[k];
      c_[i] = e.c[k];
      term_[i] = e.term[k];
      trunc_[i] = e.trunc[k];
      if (size_ == cap_) violations_ -= old_cost_[i];
      old_cost_[i] = e.c[k] > 0;
      violations_ += old_cost_[i];
      next_ = (next_ + 1) % cap_;
      if (size_ < cap_) ++size_;
      ++written_;
    }
    e.clear();
  }

  // checkpoints: counters, the sampling stream and the episodes still waiting in the
  // caches here; the committed ring through RecordRing
  void persist(sim::StateIO& io) {
    io.val("ereplay.rng", rng_);
    io.val("ereplay.next", next_);
    io.val("ereplay.size", size_);
    io.val("ereplay.violations", violations_);
    io.val("ereplay.written", written_);
    for (Cache& e : cache_) {
      io.vec("cache.x", e.x, false);
      io.vec("cache.x2", e.x2, false);
      io.vec("cache.u", e.u, false);
      io.vec("cache.r", e.r, false);
      io.vec("cache.c", e.c, false);
      io.vec("cache.term", e.term, false);
      io.vec("cache.trunc", e.trunc, false);
    }
  }
  size_t capacity() const override { return cap_; }
  uint64_t written() const override { return written_; }
  size_t record_bytes() const override { return sizeof(float) * (2 * size_t(obs_) + act_ + 2) + 2; }
  void pack(size_t i, char* out) const override {
    RecordWriter w{out};
    w.put(&x_[i * obs_], obs_);
    w.put(&x2_[i * obs_], obs_);
    w.put(&u_[i * act_], act_);
    w.put(&r_[i], 1);
    w.put(&c_[i], 1);
    w.put(&term_[i], 1);
    w.put(&trunc_[i], 1);
  }
  void unpack(size_t i, const char* in) override {
    RecordReader r{in};
    r.get(&x_[i * obs_], obs_);
    r.get(&x2_[i * obs_], obs_);
    r.get(&u_[i * act_], act_);
    r.get(&r_[i], 1);
    r.get(&c_[i], 1);
    r.get(&term_[i], 1);
    r.get(&trunc_[i], 1);
    old_cost_[i] = c_[i] > 0;
  }

  size_t size() const { return size_; }
  // share of stored transitions with c > 0
  double violation_share() const { return size_ ? double(violations_) / double(size_) : 0.0; }
  size_t pending(int env) const { return cache_[size_t(env)].r.size(); }

  // B windows of N entries
  template <typename S>
  void sample(int B, int N, SeqBatch<S>& b) {
    if (size_ == 0) throw std::logic_error("EpisodeReplay::sample: no finished episode stored yet");
    b.resize(B, N, obs_, act_);
    for (int k = 0; k < B; ++k) {
      const size_t i0 = size_t(rng_.below(size_));
      for (int n = 0; n < N; ++n) {
        const size_t i = (i0 + size_t(n)) % size_;
        const Eigen::Index row = b.row(n, k);
        if (n == 0)
          for (int j = 0; j < obs_; ++j) b.x(k, j) = S(x_[i * obs_ + j]);
        for (int j = 0; j < obs_; ++j) b.x2(row, j) = S(x2_[i * obs_ + j]);
        for (int j = 0; j < act_; ++j) b.u(row, j) = S(u_[i * act_ + j]);
        b.r(row) = S(r_[i]);
        b.c(row) = S(c_[i]);
        b.term(row) = S(term_[i]);
        b.trunc(row) = S(trunc_[i]);
      }
    }
  }

 private:
  struct Cache {
    std::vector<float> x, x2, u, r, c;
    std::vector<uint8_t> term, trunc;
    void reserve(size_t n, int obs, int act) {
      x.reserve(n * obs);
      x2.reserve(n * obs);
      u.reserve(n * act);
      r.reserve(n);
      c.reserve(n);
      term.reserve(n);
      trunc.reserve(n);
    }
    void clear() {
      x.clear();
      x2.clear();
      u.clear();
      r.clear();
      c.clear();
      term.clear();
      trunc.clear();
    }
  };
  size_t cap_;
  int obs_, act_;
  sim::Rng rng_;
  std::vector<float> x_, x2_, u_, r_, c_;
  std::vector<uint8_t> term_, trunc_, old_cost_ = std::vector<uint8_t>(cap_, 0);
  std::vector<Cache> cache_;
  size_t next_ = 0, size_ = 0, violations_ = 0;
  uint64_t written_ = 0;
};

}  // namespace fdpi::rl
