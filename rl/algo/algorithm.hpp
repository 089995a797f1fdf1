// The off-policy learner interface the trainer drives, and the per-update metrics.
#pragma once
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "rl/algo/settings.hpp"
#include "rl/buffer/replay.hpp"

namespace fdpi::rl {

// Up to 24 named scalars per update, without allocation.
struct Metrics {
  static constexpr int kMax = 24;
  std::array<const char*, kMax> names{};
  std::array<double, kMax> values{};
  int n = 0;
  void clear() { n = 0; }
  void put(const char* name, double v) {
    for (int i = 0; i < n; ++i)
      if (names[i] == name) {
        values[i] = v;
        return;
      }
    if (n < kMax) {
      names[n] = name;
      values[n++] = v;
    }
  }
};

// Thrown when a loss or parameter turns NaN/inf: names the quantity.
struct NonFinite : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <typename S>
class OffPolicyAlgorithm {
 public:
  virtual ~OffPolicyAlgorithm() = default;
  // primal policy actions in [−1, 1] for observations X; eps is standard normal noise
  virtual void act(const nn::Mat<S>& X, const nn::Mat<S>& eps, bool deterministic, nn::Mat<S>& U) = 0;
  // one gradient update on a batch
  virtual void update(const Batch<S>& b, Metrics& m) = 0;
  // the names update() reports, in order (the progress.csv columns)
  virtual std::vector<std::string> metric_names() const = 0;

  // FDPI dual sampling: actions of both policies under the same noise, and the
  // per-step clipped pre-tanh log-ratios ℓ_p = log π_d(z_p) − log π_p(z_p),
  // ℓ_d = log π_p(z_d) − log π_d(z_d)
  virtual bool has_dual() const { return false; }
  virtual void act_pair(const nn::Mat<S>&, const nn::Mat<S>&, nn::Mat<S>&, nn::Mat<S>&, S*, S*) {
    throw std::logic_error("act_pair: not a dual algorithm");
  }
  // the last update's feasible ratio (FPI family), for the dual activation rule
  virtual double feasible_ratio() const { return 0.0; }
  // the learned feasibility max(G1, G2)(x, u) per row (FPI family; false: the algorithm has none)
  virtual bool feasibility(const nn::Mat<S>& X, const nn::Mat<S>& U, Eigen::Matrix<S, Eigen::Dynamic, 1>& g) {
    (void)X, (void)U, (void)g;
    return false;
  }

  // every parameter vector, for the final parameters file and the NaN guard
  virtual std::vector<std::pair<std::string, nn::ParamVec<S>*>> parameters() = 0;
  // the whole learner state for checkpoints: parameters, targets, optimiser moments and
  // step counts, multipliers, running statistics and random streams
  virtual void persist(sim::StateIO& io) = 0;
};

// checks every parameter vector; throws NonFinite naming the first bad one
template <typename S>
void check_finite(OffPolicyAlgorithm<S>& a) {
  for (auto& [name, v] : a.parameters())
    for (S x : *v)
      if (!std::isfinite(double(x))) throw NonFinite("parameter '" + name + "' is not finite");
}

}  // namespace fdpi::rl
