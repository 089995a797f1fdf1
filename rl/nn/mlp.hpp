// Multi-layer perceptron on Eigen, batch-major (one row per sample), with explicit
// forward and backward passes. ReLU (spec algorithms §11) or tanh (OmniSafe's on-policy
// networks, §2.3) on hidden layers, linear output.
//
// All parameters live in one contiguous vector (weights then bias, layer by layer), and
// so do their gradients: Adam, global-norm clipping and Polyak averaging act on flat
// arrays. Activations are kept in workspaces that are resized only when the batch size
// changes, so repeated passes at one batch size allocate nothing.
#pragma once
#include <Eigen/Dense>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "sim/core/rng.hpp"
#include "sim/core/state_io.hpp"

namespace fdpi::rl::nn {

template <typename Scalar>
using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename Scalar>
using MatMap = Eigen::Map<Mat<Scalar>>;
template <typename Scalar>
using RowVecMap = Eigen::Map<Eigen::Matrix<Scalar, 1, Eigen::Dynamic>>;
// parameter storage: 64-byte aligned, so that every run sees the same alignment (Eigen's
// vectorised kernels peel by address: alignment changes the summation order)
template <typename Scalar>
using ParamVec = std::vector<Scalar, Eigen::aligned_allocator<Scalar>>;

// GEMM floating-point operations done by every Mlp in this thread (2·m·k·n per product),
// for the GFLOP/s counters of the benchmarks
inline std::atomic<double> g_gemm_flops{0.0};

enum class Activation { ReLU, Tanh };

template <typename Scalar>
class Mlp {
 public:
  // sizes = {in, hidden..., out}
  explicit Mlp(std::vector<int> sizes, Activation act = Activation::ReLU) : sizes_(std::move(sizes)), act_(act) {
    if (sizes_.size() < 2) throw std::invalid_argument("Mlp: needs at least an input and an output size");
    size_t n = 0;
    auto pad = [](size_t k) { return (k + 15) / 16 * 16; };  // each block starts 64-byte aligned
    for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
      if (sizes_[l] < 1 || sizes_[l + 1] < 1) throw std::invalid_argument("Mlp: layer sizes must be >= 1");
      w_offset_.push_back(n);
      n = pad(n + size_t(sizes_[l]) * sizes_[l + 1]);
      b_offset_.push_back(n);
      n = pad(n + size_t(sizes_[l + 1]));
    }
    params_.assign(n, Scalar(0));
    grads_.assign(n, Scalar(0));
  }

  int layers() const { return int(sizes_.size()) - 1; }
  int in_dim() const { return sizes_.front(); }
  int out_dim() const { return sizes_.back(); }
  const std::vector<int>& sizes() const { return sizes_; }
  size_t num_params() const { return params_.size(); }
  ParamVec<Scalar>& params() { return params_; }
  const ParamVec<Scalar>& params() const { return params_; }
  ParamVec<Scalar>& grads() { return grads_; }
  // the parameters (gradients are recomputed by every update)
  void persist(sim::StateIO& io) { io.vec("mlp.params", params_); }

  // weights of layer l (in_l × out_l) and its bias (1 × out_l)
  MatMap<Scalar> W(int l) { return MatMap<Scalar>(&params_[w_offset_[l]], sizes_[l], sizes_[l + 1]); }
  RowVecMap<Scalar> b(int l) { return RowVecMap<Scalar>(&params_[b_offset_[l]], sizes_[l + 1]); }
  MatMap<Scalar> dW(int l) { return MatMap<Scalar>(&grads_[w_offset_[l]], sizes_[l], sizes_[l + 1]); }
  RowVecMap<Scalar> db(int l) { return RowVecMap<Scalar>(&grads_[b_offset_[l]], sizes_[l + 1]); }

  // Haiku's default initialisation: weights ~ N(0, 1/fan_in) truncated at ±2σ, biases 0
  void init_truncated_normal(sim::Rng& rng) {
    for (int l = 0; l < layers(); ++l) {
      const double sd = 1.0 / std::sqrt(double(sizes_[l]));
      auto w = W(l);
      for (Eigen::Index i = 0; i < w.size(); ++i) {
        double z;
        do z = rng.normal();
        while (z < -2.0 || z > 2.0);
        w.data()[i] = Scalar(sd * z);
      }
      b(l).setZero();
    }
  }

  // PyTorch's default Linear initialisation (OmniSafe's kaiming_uniform with a = √5):
  // weights and biases ~ U(±1/√fan_in)
  void init_kaiming_uniform(sim::Rng& rng) {
    for (int l = 0; l < layers(); ++l) {
      const double bound = 1.0 / std::sqrt(double(sizes_[l]));
      auto w = W(l);
      for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = Scalar(rng.uniform(-bound, bound));
      auto bb = b(l);
      for (Eigen::Index i = 0; i < bb.size(); ++i) bb.data()[i] = Scalar(rng.uniform(-bound, bound));
    }
  }

  // Y = f(X); X is batch × in_dim. The returned reference stays valid until the next forward.
  const Mat<Scalar>& forward(const Eigen::Ref<const Mat<Scalar>>& X) {
    if (X.cols() != in_dim()) throw std::invalid_argument("Mlp::forward: input has the wrong width");
    cur_ = slot(X.rows());
    Work& w = work_[cur_];
    w.x = X;
    for (int l = 0; l < layers(); ++l) {
      const Mat<Scalar>& in = l == 0 ? w.x : w.h[l - 1];
      w.z[l].resize(X.rows(), sizes_[l + 1]);
      w.z[l].noalias() = in * W(l);
      g_gemm_flops += 2.0 * double(X.rows()) * sizes_[l] * sizes_[l + 1];
      w.z[l].rowwise() += b(l);
      if (l + 1 < layers()) {
        if (act_ == Activation::ReLU)
          w.h[l] = w.z[l].cwiseMax(Scalar(0));
        else
          w.h[l] = w.z[l].array().tanh().matrix();
      }
    }
    return w.z.back();
  }

  // Given G = dL/dY for the last forward's batch, adds dL/dθ into grads() (call
  // zero_grad() first) and, when dX is given, writes dL/dX.
  void backward(const Eigen::Ref<const Mat<Scalar>>& G, Mat<Scalar>* dX = nullptr) {
    const int L = layers();
    Work& w = work_[cur_];
    w.delta[L - 1] = G;  // dL/dz of the output layer
    for (int l = L - 1; l >= 0; --l) {
      Mat<Scalar>& d = w.delta[l];
      if (l + 1 < L) activation_grad(l, d);
      const Mat<Scalar>& in = l == 0 ? w.x : w.h[l - 1];
      dW(l).noalias() += in.transpose() * d;
      g_gemm_flops += 2.0 * double(d.rows()) * sizes_[l] * sizes_[l + 1];
      db(l) += d.colwise().sum();
      if (l > 0) {
        w.delta[l - 1].resize(d.rows(), sizes_[l]);
        w.delta[l - 1].noalias() = d * W(l).transpose();
        g_gemm_flops += 2.0 * double(d.rows()) * sizes_[l] * sizes_[l + 1];
      }
    }
    if (dX) {
      dX->resize(G.rows(), in_dim());
      dX->noalias() = w.delta[0] * W(0).transpose();
      g_gemm_flops += 2.0 * double(G.rows()) * sizes_[0] * sizes_[1];
    }
  }

  // dL/dX[:, first:] only, for the last forward's batch; no parameter gradients (a network
  // held fixed, e.g. the critics inside a policy loss, which need only dL/du)
  void backward_input(const Eigen::Ref<const Mat<Scalar>>& G, int first, Mat<Scalar>& dX) {
    const int L = layers();
    Work& w = work_[cur_];
    w.delta[L - 1] = G;
    for (int l = L - 1; l > 0; --l) {
      Mat<Scalar>& d = w.delta[l];
      if (l + 1 < L) activation_grad(l, d);
      w.delta[l - 1].resize(d.rows(), sizes_[l]);
      w.delta[l - 1].noalias() = d * W(l).transpose();
      g_gemm_flops += 2.0 * double(d.rows()) * sizes_[l] * sizes_[l + 1];
    }
    Mat<Scalar>& d0 = w.delta[0];
    if (L > 1) activation_grad(0, d0);
    const int k = in_dim() - first;
    dX.resize(G.rows(), k);
    dX.noalias() = d0 * W(0).bottomRows(k).transpose();
    g_gemm_flops += 2.0 * double(G.rows()) * k * sizes_[1];
  }

  // forward-mode derivative for the last forward's batch: out = (∂Y/∂θ)·dtheta, with the
  // parameter tangent laid out as params() (Fisher-vector products of the TRPO family)
  void jvp(const Scalar* dtheta, Mat<Scalar>& out) {
    const int L = layers();
    Work& w = work_[cur_];
    for (int l = 0; l < L; ++l) {
      const Mat<Scalar>& in = l == 0 ? w.x : w.h[l - 1];
      Eigen::Map<const Mat<Scalar>> dW(dtheta + w_offset_[l], sizes_[l], sizes_[l + 1]);
      Eigen::Map<const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>> db(dtheta + b_offset_[l], sizes_[l + 1]);
      Mat<Scalar>& jz = w.jz[l];
      jz.resize(in.rows(), sizes_[l + 1]);
      jz.noalias() = in * dW;
      if (l > 0) jz.noalias() += w.jh[l - 1] * W(l);
      jz.rowwise() += db;
      g_gemm_flops += 2.0 * double(in.rows()) * sizes_[l] * sizes_[l + 1] * (l > 0 ? 2 : 1);
      if (l + 1 < L) {
        w.jh[l] = jz;
        activation_grad(l, w.jh[l]);  // dh = f'(z) ⊙ dz
      }
    }
    out = w.jz[L - 1];
  }

  void zero_grad() { std::fill(grads_.begin(), grads_.end(), Scalar(0)); }

 private:
  // d ← d ⊙ f'(z_l): ReLU' = 1[z > 0], tanh' = 1 − tanh²
  void activation_grad(int l, Mat<Scalar>& d) const {
    const Work& w = work_[cur_];
    if (act_ == Activation::ReLU)
      d.array() *= (w.z[l].array() > Scalar(0)).template cast<Scalar>();
    else
      d.array() *= Scalar(1) - w.h[l].array().square();
  }

  // workspaces per batch size: a learner that alternates a few sizes (minibatch, its last
  // partial minibatch, the full epoch batch, one row) keeps one set each, so no pass
  // reallocates once every size has been seen
  struct Work {
    Eigen::Index rows = -1;
    Mat<Scalar> x;                            // input copy
    std::vector<Mat<Scalar>> z, h, delta;     // pre-activations, activations, dL/dz
    std::vector<Mat<Scalar>> jz, jh;          // jvp: dz, dh per layer
  };
  int slot(Eigen::Index rows) {
    for (size_t i = 0; i < work_.size(); ++i)
      if (work_[i].rows == rows) return int(i);
    work_.emplace_back();
    Work& w = work_.back();
    w.rows = rows;
    w.z.resize(layers());
    w.h.resize(layers());
    w.delta.resize(layers());
    w.jz.resize(layers());
    w.jh.resize(layers());
    return int(work_.size()) - 1;
  }

  std::vector<int> sizes_;
  Activation act_;
  std::vector<size_t> w_offset_, b_offset_;
  ParamVec<Scalar> params_, grads_;
  std::vector<Work> work_;
  int cur_ = 0;  // the workspace of the last forward
};

}  // namespace fdpi::rl::nn
