// OmniSafe's running observation normaliser (spec algorithms §2.1): running mean and
// variance (batch-merged), output (x − mean)/max(std, 1e-2) clipped to ±5; the first sample
// seeds the mean and is returned raw. Statistics update on every call of normalize().
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/core/state_io.hpp"

namespace fdpi::rl {

class RunningNormalizer {
 public:
  explicit RunningNormalizer(int dim) : mean_(dim, 0.0), m2_(dim, 0.0) {}

  // update with x, then write the normalised x into out (raw on the very first sample)
  void normalize(const float* x, float* out) {
    const int d = int(mean_.size());
    ++count_;
    if (count_ == 1) {
      for (int i = 0; i < d; ++i) mean_[i] = x[i], out[i] = x[i];
      return;
    }
    for (int i = 0; i < d; ++i) {  // Welford (batch merge of one sample)
      const double delta = x[i] - mean_[i];
      mean_[i] += delta / count_;
      m2_[i] += delta * (x[i] - mean_[i]);
    }
    apply(x, out);
  }
  // normalise with the current statistics, no update (bootstrap values of final obs)
  void apply(const float* x, float* out) const {
    const int d = int(mean_.size());
    if (count_ <= 1) {
      std::copy(x, x + d, out);
      return;
    }
    for (int i = 0; i < d; ++i) {
      const double sd = std::max(std::sqrt(m2_[i] / count_), 1e-2);
      out[i] = float(std::clamp((x[i] - mean_[i]) / sd, -5.0, 5.0));
    }
  }
  long count() const { return count_; }
  void persist(sim::StateIO& io) {
    io.vec("norm.mean", mean_);
    io.vec("norm.m2", m2_);
    io.val("norm.count", count_);
  }

 private:
  std::vector<double> mean_, m2_;
  long count_ = 0;
};

}  // namespace fdpi::rl

namespace fdpi::rl {

// FCSRL's MeanStdNormalizer (baselines' RunningMeanStd; spec algorithms §17): mean 0,
// variance 1 and a count of 1e-4 to start; update() merges a batch's mean and
// (population) variance; apply() gives clip((x − mean)/√(var + 1e-20), ±50). The trainer
// updates it with the training envs' observations only and applies it when batches are
// sampled (the replay keeps raw observations).
class MeanStdNormalizer {
 public:
  explicit MeanStdNormalizer(int dim) : mean_(dim, 0.0), var_(dim, 1.0), bm_(dim), bv_(dim) {}

  // merge rows × dim samples (row-major)
  void update(const float* x, int rows) {
    const int d = int(mean_.size());
    std::fill(bm_.begin(), bm_.end(), 0.0);
    std::fill(bv_.begin(), bv_.end(), 0.0);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < d; ++j) bm_[j] += x[size_t(i) * d + j];
    for (int j = 0; j < d; ++j) bm_[j] /= rows;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < d; ++j) {
        const double e = x[size_t(i) * d + j] - bm_[j];
        bv_[j] += e * e;
      }
    const double n = rows, tot = count_ + n;
    for (int j = 0; j < d; ++j) {
      const double delta = bm_[j] - mean_[j], bvar = bv_[j] / n;
      const double m2 = var_[j] * count_ + bvar * n + delta * delta * count_ * n / tot;
      mean_[j] += delta * n / tot;
      var_[j] = m2 / tot;
    }
    count_ = tot;
  }
  // normalise rows × dim values in place
  template <typename S>
  void apply(S* x, long rows) const {
    const int d = int(mean_.size());
    for (long i = 0; i < rows; ++i)
      for (int j = 0; j < d; ++j) {
        S& v = x[size_t(i) * d + j];
        v = S(std::clamp((double(v) - mean_[j]) / std::sqrt(var_[j] + 1e-20), -50.0, 50.0));
      }
  }
  double mean(int j) const { return mean_[j]; }
  double var(int j) const { return var_[j]; }
  double count() const { return count_; }
  void persist(sim::StateIO& io) {
    io.vec("meanstd.mean", mean_);
    io.vec("meanstd.var", var_);
    io.val("meanstd.count", count_);
  }

 private:
  std::vector<double> mean_, var_, bm_, bv_;
  double count_ = 1e-4;
};

}  // namespace fdpi::rl
