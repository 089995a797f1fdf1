// The cost-fit instrument (`fdpi analyze cost-fit`): can a critic of G's shape learn the
// one-step cost c from a set of inputs? It regresses c on (inputs, action) — G's eq. 9 target
// with γ_c = 0 — by Adam on the squared error, and is read by its mean prediction where c = 1
// and where c = 0, on the samples fitted on and on fresh ones. Input sets: `all` (the whole
// observation, as G), `hazard` (the hazard lidar bins), `nearest` (their largest bin alone)
// and `rest` (the observation without the hazard bins).
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "rl/buffer/replay.hpp"
#include "rl/nn/critic.hpp"
#include "sim/core/env.hpp"

namespace fdpi::rl::analysis {

class CostFitCritic {
 public:
  // std::invalid_argument for an unknown input set; the net is initialised from init_seed
  CostFitCritic(const std::string& inputs, const sim::EnvSpec& spec, const std::vector<int>& hidden,
                const nn::AdamConfig& opt, uint64_t init_seed);
  int dims() const { return k_; }

  // one Adam step on the batch's mean of (y − c)², c the 0/1 violation; that mean
  double update(const Batch<float>& b);

  // the mean prediction over the rows i < n of (X, U) with want(i); NaN where there is none
  double mean_where(const nn::Mat<float>& X, const nn::Mat<float>& U, long n, const std::function<bool(long)>& want);

  // By depth: predictions grouped by the state's largest hazard bin into the bands of
  // `edges` (depth_edges), for up to four groups of states (group(i) in 0..3, −1 to skip).
  struct Bands {
    std::vector<double> edges;
    std::vector<long> count[4];
    std::vector<double> sum[4];
    explicit Bands(std::vector<double> e);
  };
  void tally(const nn::Mat<float>& X, const nn::Mat<float>& U, long n, const std::function<int(long)>& group,
             Bands& bands);

 private:
  void pick(const nn::Mat<float>& X, long first, long n);  // the input columns of rows first.. into xs_
  std::vector<int> cols_, hazard_;
  bool nearest_ = false;
  int k_ = 0;
  nn::Critic<float> net_;
  nn::Mat<float> xs_, dy_;
};

// The depth bands of the largest hazard bin. The stock lidar reads 1 − d/range of the nearest
// hazard centre (inside a hazard of radius r above 1 − r/range). The ray lidar reads
// exp(−distance to the edge) ≤ 1 outside; inside, its largest bin is exp(d + r) for the centre
// distance d, in [1.22, 1.49]: 1.35 parts the inner half (d < 0.1) from the outer.
std::vector<double> depth_edges(sim::HazardReading reading);

}  // namespace fdpi::rl::analysis
