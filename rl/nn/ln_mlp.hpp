// FCSRL's MLP block (spec algorithms §17): each hidden layer is a bias-free linear map,
// LayerNorm (learned gain and shift, eps 1e-5) and SiLU; the output layer is linear, with
// or without a bias. With no hidden layers it is a plain linear layer (the encoders' W₀,
// the bias-free predictor). PyTorch's default initialisation: weights and biases
// U(±1/√fan_in), LayerNorm gain 1 and shift 0.
//
// One network is applied several times inside one loss (the latent-dynamics unroll runs
// the same net four times), so activations are kept per "tape": forward(X, tape) and
// backward(G, dX, tape) address the same record; each (tape, batch size) keeps its own
// workspace, so repeated passes allocate nothing.
#pragma once
#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "rl/nn/mlp.hpp"
#include "sim/core/rng.hpp"

namespace fdpi::rl::nn {

template <typename S>
class LnMlp {
 public:
  static constexpr double kLnEps = 1e-5;

  // sizes = {in, hidden..., out}
  explicit LnMlp(std::vector<int> sizes, bool out_bias = true) : sizes_(std::move(sizes)), out_bias_(out_bias) {
    if (sizes_.size() < 2) throw std::invalid_argument("LnMlp: needs at least an input and an output size");
    auto pad = [](size_t k) { return (k + 15) / 16 * 16; };
    size_t n = 0;
    for (size_t l = 0; l + 1 < sizes_.size(); ++l) {
      if (sizes_[l] < 1 || sizes_[l + 1] < 1) throw std::invalid_argument("LnMlp: layer sizes must be >= 1");
      w_off_.push_back(n);
      n = pad(n + size_t(sizes_[l]) * sizes_[l + 1]);
      a_off_.push_back(n);  // hidden: LN gain then shift; output: bias (if any)
      const bool hidden = l + 2 < sizes_.size();
      n = pad(n + size_t(sizes_[l + 1]) * (hidden ? 2 : (out_bias_ ? 1 : 0)));
    }
    params_.assign(n, S(0));
    grads_.assign(n, S(0));
    wt_.assign(n, S(0));  // Wᵀ of each layer at its weights' offset (backward passes)
  }

  int layers() const { return int(sizes_.size()) - 1; }
  int in_dim() const { return sizes_.front(); }
  int out_dim() const { return sizes_.back(); }
  size_t num_params() const { return params_.size(); }
  ParamVec<S>& params() { return params_; }
  const ParamVec<S>& params() const { return params_; }
  ParamVec<S>& grads() { return grads_; }
  void persist(sim::StateIO& io) { io.vec("lnmlp.params", params_); }
  void zero_grad() { std::fill(grads_.begin(), grads_.end(), S(0)); }

  MatMap<S> W(int l) { return MatMap<S>(&params_[w_off_[l]], sizes_[l], sizes_[l + 1]); }
  MatMap<S> dW(int l) { return MatMap<S>(&grads_[w_off_[l]], sizes_[l], sizes_[l + 1]); }
  RowVecMap<S> gain(int l) { return RowVecMap<S>(&params_[a_off_[l]], sizes_[l + 1]); }
  RowVecMap<S> shift(int l) { return RowVecMap<S>(&params_[a_off_[l] + sizes_[l + 1]], sizes_[l + 1]); }
  RowVecMap<S> bias() { return RowVecMap<S>(&params_[a_off_.back()], out_dim()); }
  RowVecMap<S> dgain(int l) { return RowVecMap<S>(&grads_[a_off_[l]], sizes_[l + 1]); }
  RowVecMap<S> dshift(int l) { return RowVecMap<S>(&grads_[a_off_[l] + sizes_[l + 1]], sizes_[l + 1]); }
  RowVecMap<S> dbias() { return RowVecMap<S>(&grads_[a_off_.back()], out_dim()); }

  void init_torch_default(sim::Rng& rng) {
    for (int l = 0; l < layers(); ++l) {
      const double bound = 1.0 / std::sqrt(double(sizes_[l]));
      auto w = W(l);
      for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = S(rng.uniform(-bound, bound));
      if (l + 1 < layers()) {
        gain(l).setOnes();
        shift(l).setZero();
      } else if (out_bias_) {
        auto b = bias();
        for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = S(rng.uniform(-bound, bound));
      }
    }
  }

  // Y = f(X), recorded on `tape`; the reference stays valid until the next forward on
  // the same tape and batch size
  const Mat<S>& forward(const Eigen::Ref<const Mat<S>>& X, int tape = 0) {
    if (X.cols() != in_dim()) throw std::invalid_argument("LnMlp::forward: input has the wrong width");
    Work& w = work_[slot(X.rows(), tape)];
    w.x = X;
    const int L = layers();
    for (int l = 0; l < L; ++l) {
      const Mat<S>& in = l == 0 ? w.x : w.h[l - 1];
      Mat<S>& z = w.z[l];
      linear::forward(in, &params_[w_off_[l]], sizes_[l + 1], z);
      if (l + 1 == L) {
        if (out_bias_) z.rowwise() += bias();
        break;
      }
      // LayerNorm per row: n̂ = (z − μ)/√(σ² + eps), y = g ⊙ n̂ + s, h = y·sigmoid(y)
      Mat<S>& nh = w.nhat[l];
      Eigen::Matrix<S, Eigen::Dynamic, 1>& rs = w.rstd[l];
      nh.resize(z.rows(), z.cols());
      rs.resize(z.rows());
      Mat<S>& y = w.y[l];
      Mat<S>& sg = w.sg[l];
      Mat<S>& h = w.h[l];
      y.resize(z.rows(), z.cols());
      sg.resize(z.rows(), z.cols());
      h.resize(z.rows(), z.cols());
      const Eigen::Index n = z.cols();
      const auto g = gain(l).array();
      const auto sh = shift(l).array();
      // row by row, so that each row's passes stay in L1
      for (Eigen::Index i = 0; i < z.rows(); ++i) {
        const S mu = z.row(i).sum() / S(n);
        const S var = (z.row(i).array() - mu).square().sum() / S(n);
        rs(i) = S(1) / std::sqrt(var + S(kLnEps));
        nh.row(i) = (z.row(i).array() - mu) * rs(i);
        y.row(i) = (nh.row(i).array() * g + sh).matrix();
        sg.row(i) = (S(1) / (S(1) + (-y.row(i).array()).exp())).matrix();
        h.row(i) = (y.row(i).array() * sg.row(i).array()).matrix();
      }
    }
    return w.z.back();
  }

  // the output of the forward recorded on `tape` at this batch size
  const Mat<S>& output(Eigen::Index rows, int tape = 0) const { return work_[find(rows, tape)].z.back(); }

  // G = dL/dY for the forward recorded on `tape` (batch size G.rows()): adds dL/dθ into
  // grads() when params is true, and writes dL/dX when dX is given
  void backward(const Eigen::Ref<const Mat<S>>& G, Mat<S>* dX, int tape = 0, bool params = true) {
    Work& w = work_[find(G.rows(), tape)];
    const int L = layers();
    w.delta[L - 1] = G;
    for (int l = L - 1; l >= 0; --l) {
      Mat<S>& d = w.delta[l];  // dL/dh_l on entry for a hidden layer, dL/dz_l after
      if (l + 1 < L) {
        // through SiLU: h' = σ(y)(1 + y(1 − σ(y)))
        const auto& y = w.y[l].array();
        const auto& sg = w.sg[l].array();
        d.array() *= sg * (S(1) + y * (S(1) - sg));
        // through the affine LN output
        if (params) {
          dgain(l) += (d.array() * w.nhat[l].array()).matrix().colwise().sum();
          dshift(l) += d.colwise().sum();
        }
        d.array().rowwise() *= gain(l).array();
        // through the normalisation: dz = rstd·(dn̂ − mean(dn̂) − n̂·mean(dn̂ ⊙ n̂))
        const Eigen::Index n = d.cols();
        for (Eigen::Index i = 0; i < d.rows(); ++i) {
          const S m1 = d.row(i).sum() / S(n);
          const S m2 = d.row(i).dot(w.nhat[l].row(i)) / S(n);
          d.row(i) = w.rstd[l](i) * (d.row(i).array() - m1 - w.nhat[l].row(i).array() * m2).matrix();
        }
      } else if (params && out_bias_) {
        dbias() += d.colwise().sum();
      }
      const Mat<S>& in = l == 0 ? w.x : w.h[l - 1];
      if (params) linear::grad_w(in, d, &grads_[w_off_[l]]);
      if (l > 0 || dX) {
        // Wᵀ copied from the current weights (libxsmm reads no transposed first operand)
        S* wt = &wt_[w_off_[l]];
        gemm::transpose(sizes_[l], sizes_[l + 1], &params_[w_off_[l]], sizes_[l + 1], wt, sizes_[l]);
        linear::grad_x(d, wt, sizes_[l], sizes_[l], l > 0 ? w.delta[l - 1] : *dX);
      }
    }
  }

 private:
  struct Work {
    Eigen::Index rows = -1;
    int tape = -1;
    Mat<S> x;
    std::vector<Mat<S>> z, nhat, y, sg, h, delta;
    std::vector<Eigen::Matrix<S, Eigen::Dynamic, 1>> rstd;
  };
  int find(Eigen::Index rows, int tape) const {
    for (size_t i = 0; i < work_.size(); ++i)
      if (work_[i].rows == rows && work_[i].tape == tape) return int(i);
    throw std::logic_error("LnMlp::backward: no forward recorded on this tape at this batch size");
  }
  int slot(Eigen::Index rows, int tape) {
    for (size_t i = 0; i < work_.size(); ++i)
      if (work_[i].rows == rows && work_[i].tape == tape) return int(i);
    work_.emplace_back();
    Work& w = work_.back();
    w.rows = rows;
    w.tape = tape;
    const int L = layers();
    w.z.resize(L);
    w.nhat.resize(L);
    w.y.resize(L);
    w.sg.resize(L);
    w.h.resize(L);
    w.delta.resize(L);
    w.rstd.resize(L);
    return int(work_.size()) - 1;
  }

  std::vector<int> sizes_;
  bool out_bias_;
  std::vector<size_t> w_off_, a_off_;
  ParamVec<S> params_, grads_, wt_;
  std::vector<Work> work_;
};

// TD7's AvgL1Norm per row: y = v / max(mean|v|, 1e-8). backward() turns dL/dy into dL/dv
// for the rows of the last forward (kept in m).
template <typename S>
struct AvgL1Norm {
  static constexpr double kEps = 1e-8;
  Eigen::Matrix<S, Eigen::Dynamic, 1> m;  // per-row max(mean|v|, eps)
  template <typename In, typename Out>
  void forward(const In& v, Out&& y) {
    m.resize(v.rows());
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      m(i) = std::max(v.row(i).cwiseAbs().sum() / S(v.cols()), S(kEps));
      y.row(i) = v.row(i) / m(i);
    }
  }
  // dv = g/m − sign(v)·(g·v)/(n·m²) where mean|v| > eps (else g/eps)
  template <typename V, typename G, typename Out>
  void backward(const V& v, const G& g, Out&& dv) const {
    const S n = S(v.cols());
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      const S mi = m(i);
      if (mi > S(kEps)) {
        const S gv = g.row(i).dot(v.row(i));
        dv.row(i) = g.row(i) / mi - v.row(i).array().sign().matrix() * (gv / (n * mi * mi));
      } else {
        dv.row(i) = g.row(i) / mi;
      }
    }
  }
};

}  // namespace fdpi::rl::nn
