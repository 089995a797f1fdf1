// Multi-layer perceptron, batch-major (one row per sample), with explicit forward and
// backward passes: Eigen matrices for the workspaces, the GEMM engine (rl/nn/gemm.hpp,
// libxsmm) for the products. ReLU (spec algorithms §11) or tanh (OmniSafe's on-policy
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
#include <type_traits>
#include <vector>

#include "rl/nn/gemm.hpp"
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

// GEMM inputs of a network: fp32 (the default), or bf16 with fp32 accumulation (float
// networks only; parameters, optimiser, activations and losses stay fp32)
enum class Precision { FP32, BF16 };

// The three products of a linear layer on the GEMM engine (rl/nn/gemm.hpp), on row-major
// Eigen workspaces; W is in×out row-major, Wt its transpose (out×in, row stride ldwt).
namespace linear {
template <typename S>
constexpr bool bf16(Precision p) {
  return std::is_same_v<S, float> && p == Precision::BF16;
}
// z = in·W
template <typename S>
void forward(const Mat<S>& in, const S* W, int out, Mat<S>& z, Precision p = Precision::FP32) {
  const int rows = int(in.rows()), k = int(in.cols());
  z.resize(rows, out);
  if constexpr (std::is_same_v<S, float>)
    if (bf16<S>(p)) {
      gemm::nn_bf16(rows, out, k, in.data(), k, W, out, z.data(), out, false);
      g_gemm_flops += 2.0 * double(rows) * k * out;
      return;
    }
  gemm::nn(rows, out, k, in.data(), k, W, out, z.data(), out, false);
  g_gemm_flops += 2.0 * double(rows) * k * out;
}
// dW += inᵀ·d
template <typename S>
void grad_w(const Mat<S>& in, const Mat<S>& d, S* dW, Precision p = Precision::FP32) {
  const int rows = int(in.rows()), k = int(in.cols()), out = int(d.cols());
  if constexpr (std::is_same_v<S, float>)
    if (bf16<S>(p)) {
      gemm::tn_bf16(k, out, rows, in.data(), k, d.data(), out, dW, out, true);
      g_gemm_flops += 2.0 * double(rows) * k * out;
      return;
    }
  gemm::tn(k, out, rows, in.data(), k, d.data(), out, dW, out, true);
  g_gemm_flops += 2.0 * double(rows) * k * out;
}
// bf16: dx = d·Wᵀ for the input columns from `first` on, reading W (in×out) directly
inline void grad_x_bf16(const Mat<float>& d, const float* W, int out, int first, int width, Mat<float>& dx) {
  const int rows = int(d.rows());
  dx.resize(rows, width);
  gemm::nn_bf16(rows, width, out, d.data(), out, W + size_t(first) * out, out, dx.data(), width, false, true);
  g_gemm_flops += 2.0 * double(rows) * width * out;
}
// dx = d·Wᵀ for the `width` input columns whose transposed weights start at Wt
template <typename S>
void grad_x(const Mat<S>& d, const S* Wt, int ldwt, int width, Mat<S>& dx) {
  const int rows = int(d.rows()), out = int(d.cols());
  dx.resize(rows, width);
  gemm::nn(rows, width, out, d.data(), out, Wt, ldwt, dx.data(), width, false);
  g_gemm_flops += 2.0 * double(rows) * width * out;
}
}  // namespace linear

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
    wt_.assign(n, Scalar(0));  // Wᵀ of each layer at its weights' offset (backward passes)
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
      if (l + 1 < layers()) {  // hidden: h = f(x·W + b) in place (f' needs only h)
        linear::forward(in, &params_[w_offset_[l]], sizes_[l + 1], w.h[l], prec_);
        bias_act(l, w.h[l]);
      } else {
        linear::forward(in, &params_[w_offset_[l]], sizes_[l + 1], w.z[l], prec_);
        w.z[l].rowwise() += b(l);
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
      linear::grad_w(in, d, &grads_[w_offset_[l]], prec_);
      db(l) += d.colwise().sum();
      if (l > 0) grad_x(l, d, 0, w.delta[l - 1]);
    }
    if (dX) grad_x(0, w.delta[0], 0, *dX);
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
      grad_x(l, d, 0, w.delta[l - 1]);
    }
    Mat<Scalar>& d0 = w.delta[0];
    if (L > 1) activation_grad(0, d0);
    grad_x(0, d0, first, dX);
  }

  // forward-mode derivative for the last forward's batch: out = (∂Y/∂θ)·dtheta, with the
  // parameter tangent laid out as params() (Fisher-vector products of the TRPO family)
  void jvp(const Scalar* dtheta, Mat<Scalar>& out) {
    const int L = layers();
    Work& w = work_[cur_];
    for (int l = 0; l < L; ++l) {
      const Mat<Scalar>& in = l == 0 ? w.x : w.h[l - 1];
      Eigen::Map<const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>> db(dtheta + b_offset_[l], sizes_[l + 1]);
      Mat<Scalar>& jz = w.jz[l];
      linear::forward(in, dtheta + w_offset_[l], sizes_[l + 1], jz);  // x·dW
      if (l > 0) {  // + dh·W
        const int rows = int(in.rows()), k = sizes_[l], out = sizes_[l + 1];
        gemm::nn(rows, out, k, w.jh[l - 1].data(), k, &params_[w_offset_[l]], out, jz.data(), out, true);
        g_gemm_flops += 2.0 * double(rows) * k * out;
      }
      jz.rowwise() += db;
      if (l + 1 < L) {
        w.jh[l] = jz;
        activation_grad(l, w.jh[l]);  // dh = f'(z) ⊙ dz
      }
    }
    out = w.jz[L - 1];
  }

  void zero_grad() { std::fill(grads_.begin(), grads_.end(), Scalar(0)); }

  // the GEMM inputs of forward and backward passes (jvp stays fp32); bf16 only for float
  void set_precision(Precision p) {
    if (p == Precision::BF16 && !std::is_same_v<Scalar, float>)
      throw std::invalid_argument("Mlp: bf16 GEMM inputs are for float networks only");
    prec_ = p;
  }
  Precision precision() const { return prec_; }

 private:
  // d ← d ⊙ f'(z_l): ReLU' = 1[h > 0] (h = max(z, 0), so h > 0 exactly where z > 0), tanh' = 1 − h².
  // (plain loops, one pass, vectorised; a masked ReLU' entry is +0 whatever the sign of d)
  void activation_grad(int l, Mat<Scalar>& d) const {
    const Scalar* h = work_[cur_].h[l].data();
    Scalar* dd = d.data();
    const Eigen::Index n = d.size();
    if (act_ == Activation::ReLU) {
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) dd[i] = h[i] > Scalar(0) ? dd[i] : Scalar(0);
    } else {
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) dd[i] *= Scalar(1) - h[i] * h[i];
    }
  }
  // h ← f(h + b), in place
  void bias_act(int l, Mat<Scalar>& h) const {
    const int cols = sizes_[l + 1];
    const Scalar* bb = &params_[b_offset_[l]];
    if (act_ == Activation::Tanh) {  // Eigen's vectorised tanh (a scalar std::tanh loop cost 6x)
      h.rowwise() += Eigen::Map<const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>>(bb, cols);
      h = h.array().tanh().matrix();
      return;
    }
    for (Eigen::Index r = 0; r < h.rows(); ++r) {
      Scalar* hr = h.data() + r * cols;
#pragma omp simd
      for (int j = 0; j < cols; ++j) {
        const Scalar z = hr[j] + bb[j];
        hr[j] = z > Scalar(0) ? z : Scalar(0);
      }
    }
  }

  // Wᵀ of layer l from input row `first` on (out × (in − first), row stride in), copied from
  // the current weights: dX needs it and libxsmm reads no transposed first operand. Made at
  // every backward pass, so it can never be stale (a 256×256 copy: microseconds).
  // dx = d·W(l)ᵀ for layer l's input columns from `first` on
  void grad_x(int l, const Mat<Scalar>& d, int first, Mat<Scalar>& dx) {
    if constexpr (std::is_same_v<Scalar, float>)
      if (linear::bf16<Scalar>(prec_)) {
        linear::grad_x_bf16(d, &params_[w_offset_[l]], sizes_[l + 1], first, sizes_[l] - first, dx);
        return;
      }
    linear::grad_x(d, transposed(l, first), sizes_[l], sizes_[l] - first, dx);
  }
  const Scalar* transposed(int l, int first) {
    const int in = sizes_[l], out = sizes_[l + 1];
    Scalar* wt = &wt_[w_offset_[l]];
    gemm::transpose(in - first, out, &params_[w_offset_[l] + size_t(first) * out], out, wt + first, in);
    return wt + first;
  }

  // workspaces per batch size: a learner that alternates a few sizes (minibatch, its last
  // partial minibatch, the full epoch batch, one row) keeps one set each, so no pass
  // reallocates once every size has been seen
  struct Work {
    Eigen::Index rows = -1;
    Mat<Scalar> x;                            // input copy
    std::vector<Mat<Scalar>> z, h, delta;     // output pre-activation (z.back()), activations, dL/dz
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
  ParamVec<Scalar> params_, grads_, wt_;
  std::vector<Work> work_;
  int cur_ = 0;
  Precision prec_ = Precision::FP32;  // the workspace of the last forward
};

}  // namespace fdpi::rl::nn
