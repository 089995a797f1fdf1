// OmniSafe's running observation normaliser (spec algorithms §2.1): running mean and
// variance (batch-merged), output (x − mean)/max(std, 1e-2) clipped to ±5; the first sample
// seeds the mean and is returned raw. Statistics update on every call of normalize().
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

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

 private:
  std::vector<double> mean_, m2_;
  long count_ = 0;
};

}  // namespace fdpi::rl
