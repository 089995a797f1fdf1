// FCSRL's networks (spec algorithms §17, fcsrl/network/representation.py), built from
// LnMlp blocks:
//   encoder   z_s = AvgL1Norm(MLP_s(x)),  z_sa = MLP_sa([z_s, u])
//   actor     π(x, z_s) = tanh(MLP([AvgL1Norm(W₀x + b₀), z_s]))
//   critic    Q(x, u, z_s, z_sa) = MLP([AvgL1Norm(W₀[x, u] + b₀), z_s, z_sa])
// Each block keeps its intermediate values per batch size (acting on the envs' rows and
// learning on a batch alternate without reallocating); backward() refers to the last
// forward. FCSRL clips no gradient; every block has plain Adam groups.
#pragma once
#include <array>
#include <deque>
#include <utility>
#include <vector>

#include "rl/nn/adam.hpp"
#include "rl/nn/ln_mlp.hpp"

namespace fdpi::rl::nn {

inline std::vector<int> ln_sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> s = {in};
  s.insert(s.end(), hidden.begin(), hidden.end());
  s.push_back(out);
  return s;
}

// one T per batch size; references stay valid when a new size is added
template <typename T>
class PerRows {
 public:
  T& at(Eigen::Index rows) {
    for (auto& p : v_)
      if (p.first == rows) return p.second;
    v_.emplace_back(rows, T{});
    return v_.back().second;
  }

 private:
  std::deque<std::pair<Eigen::Index, T>> v_;
};

// an LnMlp with its Adam
template <typename S>
struct Trained {
  LnMlp<S> net;
  Adam<S> adam;
  Trained(std::vector<int> sizes, double lr, bool out_bias = true)
      : net(std::move(sizes), out_bias), adam(net.num_params(), config(lr)) {}
  static AdamConfig config(double lr) {
    AdamConfig c;
    c.lr = lr;
    c.clip_norm = 0;  // FCSRL clips no gradient
    return c;
  }
  void step() { adam.step(net.params().data(), net.grads().data()); }
  void persist(sim::StateIO& io) {
    net.persist(io);
    adam.persist(io);
  }
};

// the bookkeeping every FCSRL block shares over its two trained parts, listed by
// D::parts() in initialisation order
template <typename S, typename D>
struct TwoParts {
  void zero_grad() {
    for (Trained<S>* t : self().parts()) t->net.zero_grad();
  }
  void step() {
    for (Trained<S>* t : self().parts()) t->step();
  }
  void init(sim::Rng& rng) {
    for (Trained<S>* t : self().parts()) t->net.init_torch_default(rng);
  }
  void copy_from(const D& o) {
    const auto mine = self().parts(), theirs = o.parts();
    for (size_t i = 0; i < mine.size(); ++i) mine[i]->net.params() = theirs[i]->net.params();
  }
  void persist(sim::StateIO& io) {
    for (Trained<S>* t : self().parts()) t->persist(io);
  }
  void polyak_from(const D& o, double tau) {
    const auto mine = self().parts(), theirs = o.parts();
    for (size_t i = 0; i < mine.size(); ++i) nn::polyak(mine[i]->net.params(), theirs[i]->net.params(), tau);
  }

 private:
  D& self() { return static_cast<D&>(*this); }
};

// the state and state-action encoders
template <typename S>
struct Encoder : TwoParts<S, Encoder<S>> {
  Trained<S> zs_net, zsa_net;
  struct Buf {
    AvgL1Norm<S> norm;
    Mat<S> zs, in, dpre;
  };
  PerRows<Buf> buf;
  Buf* cur = nullptr;  // of the last zs()

  Encoder(int obs, int act, int z, const std::vector<int>& hidden, double lr)
      : zs_net(ln_sizes(obs, hidden, z), lr), zsa_net(ln_sizes(z + act, hidden, z), lr) {}
  int z_dim() const { return zs_net.net.out_dim(); }

  const Mat<S>& zs(const Eigen::Ref<const Mat<S>>& X) {
    cur = &buf.at(X.rows());
    const Mat<S>& pre = zs_net.net.forward(X);
    cur->zs.resize(pre.rows(), pre.cols());
    cur->norm.forward(pre, cur->zs);
    return cur->zs;
  }
  // dL/dθ of MLP_s for dL/dz_s of the last zs()
  void zs_backward(const Eigen::Ref<const Mat<S>>& dZ) {
    const Mat<S>& pre = zs_net.net.output(dZ.rows());
    cur->dpre.resize(pre.rows(), pre.cols());
    cur->norm.backward(pre, dZ, cur->dpre);
    zs_net.net.backward(cur->dpre, nullptr);
  }
  // z_sa for rows [Z, U], recorded on `tape`
  const Mat<S>& zsa(const Eigen::Ref<const Mat<S>>& Z, const Eigen::Ref<const Mat<S>>& U, int tape = 0) {
    Mat<S>& in = buf.at(Z.rows()).in;
    in.resize(Z.rows(), Z.cols() + U.cols());
    in.leftCols(Z.cols()) = Z;
    in.rightCols(U.cols()) = U;
    return zsa_net.net.forward(in, tape);
  }
  std::array<Trained<S>*, 2> parts() { return {&zs_net, &zsa_net}; }
  std::array<const Trained<S>*, 2> parts() const { return {&zs_net, &zsa_net}; }
};

// the deterministic encoded actor
template <typename S>
struct EncodedActor : TwoParts<S, EncodedActor<S>> {
  Trained<S> l0, net;
  struct Buf {
    AvgL1Norm<S> norm;
    Mat<S> pre, in, a, da, din, dpre;
  };
  PerRows<Buf> buf;
  Buf* cur = nullptr;
  int h0;

  EncodedActor(int obs, int act, int z, const std::vector<int>& hidden, double lr)
      : l0({obs, hidden.front()}, lr), net(ln_sizes(hidden.front() + z, hidden, act), lr), h0(hidden.front()) {}

  const Mat<S>& forward(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& Zs) {
    Buf& b = *(cur = &buf.at(X.rows()));
    b.pre = l0.net.forward(X);
    b.in.resize(X.rows(), h0 + Zs.cols());
    b.norm.forward(b.pre, b.in.leftCols(h0));
    b.in.rightCols(Zs.cols()) = Zs;
    b.a = net.net.forward(b.in).array().tanh().matrix();
    return b.a;
  }
  // dL/dθ (accumulated) for dL/da of the last forward
  void backward(const Eigen::Ref<const Mat<S>>& dA) {
    Buf& b = *cur;
    b.da = (dA.array() * (S(1) - b.a.array().square())).matrix();
    net.net.backward(b.da, &b.din);
    b.dpre.resize(b.pre.rows(), h0);
    b.norm.backward(b.pre, b.din.leftCols(h0), b.dpre);
    l0.net.backward(b.dpre, nullptr);
  }
  std::array<Trained<S>*, 2> parts() { return {&l0, &net}; }
  std::array<const Trained<S>*, 2> parts() const { return {&l0, &net}; }
};

// an encoded critic (one ensemble member)
template <typename S>
struct EncodedCritic : TwoParts<S, EncodedCritic<S>> {
  Trained<S> l0, net;
  struct Buf {
    AvgL1Norm<S> norm;
    Mat<S> xu, pre, in, din, dpre, dxu;
  };
  PerRows<Buf> buf;
  Buf* cur = nullptr;
  int obs, act, h0;
  Mat<S> scratch, du, dzsa;  // the losses' per-member dL/dQ, dL/du, dL/dz_sa (parallel members)

  EncodedCritic(int obs_dim, int act_dim, int z, const std::vector<int>& hidden, double lr)
      : l0({obs_dim + act_dim, hidden.front()}, lr), net(ln_sizes(hidden.front() + 2 * z, hidden, 1), lr),
        obs(obs_dim), act(act_dim), h0(hidden.front()) {}

  const Mat<S>& forward(const Eigen::Ref<const Mat<S>>& X, const Eigen::Ref<const Mat<S>>& U,
                        const Eigen::Ref<const Mat<S>>& Zs, const Eigen::Ref<const Mat<S>>& Zsa) {
    Buf& b = *(cur = &buf.at(X.rows()));
    b.xu.resize(X.rows(), obs + act);
    b.xu.leftCols(obs) = X;
    b.xu.rightCols(act) = U;
    b.pre = l0.net.forward(b.xu);
    const Eigen::Index z = Zs.cols();
    b.in.resize(X.rows(), h0 + 2 * z);
    b.norm.forward(b.pre, b.in.leftCols(h0));
    b.in.middleCols(h0, z) = Zs;
    b.in.rightCols(z) = Zsa;
    return net.net.forward(b.in);
  }
  // for dL/dQ of the last forward: dL/dθ when params, and (if given) dL/du and dL/dz_sa
  void backward(const Eigen::Ref<const Mat<S>>& dQ, bool params, Mat<S>* dU, Mat<S>* dZsa) {
    Buf& b = *cur;
    net.net.backward(dQ, &b.din, 0, params);
    b.dpre.resize(b.pre.rows(), h0);
    b.norm.backward(b.pre, b.din.leftCols(h0), b.dpre);
    if (params || dU) l0.net.backward(b.dpre, dU ? &b.dxu : nullptr, 0, params);
    if (dU) *dU = b.dxu.rightCols(act);
    if (dZsa) {
      const Eigen::Index z = (b.din.cols() - h0) / 2;
      *dZsa = b.din.rightCols(z);
    }
  }
  std::array<Trained<S>*, 2> parts() { return {&l0, &net}; }
  std::array<const Trained<S>*, 2> parts() const { return {&l0, &net}; }
};

}  // namespace fdpi::rl::nn
