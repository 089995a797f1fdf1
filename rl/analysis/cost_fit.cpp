#include "rl/analysis/cost_fit.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/core/rng.hpp"

namespace fdpi::rl::analysis {
namespace {

std::vector<int> columns(const std::string& inputs, const sim::EnvSpec& spec) {
  const std::vector<int>& hz = spec.hazard_obs;
  std::vector<int> cols;
  if (inputs == "all") {
    for (int j = 0; j < spec.obs_dim; ++j) cols.push_back(j);
  } else if (inputs == "hazard") {
    cols = hz;
  } else if (inputs == "rest") {
    for (int j = 0; j < spec.obs_dim; ++j)
      if (std::find(hz.begin(), hz.end(), j) == hz.end()) cols.push_back(j);
  } else if (inputs != "nearest") {
    throw std::invalid_argument("cost-fit inputs are all, hazard, rest or nearest, not '" + inputs + "'");
  }
  return cols;
}

}  // namespace

CostFitCritic::CostFitCritic(const std::string& inputs, const sim::EnvSpec& spec, const std::vector<int>& hidden,
                             const nn::AdamConfig& opt, uint64_t init_seed)
    : cols_(columns(inputs, spec)),
      hazard_(spec.hazard_obs),
      nearest_(inputs == "nearest"),
      k_(nearest_ ? 1 : int(cols_.size())),
      net_(k_, spec.act_dim, hidden, 1, opt) {
  sim::Rng rng(init_seed);
  net_.init(rng);
}

void CostFitCritic::pick(const nn::Mat<float>& X, long first, long n) {
  xs_.resize(n, k_);
  for (long i = 0; i < n; ++i) {
    if (nearest_) {
      xs_(i, 0) = sim::largest_hazard_bin(X.row(first + i).data(), hazard_);
      continue;
    }
    for (int j = 0; j < k_; ++j) xs_(i, j) = X(first + i, cols_[size_t(j)]);
  }
}

double CostFitCritic::update(const Batch<float>& b) {
  const int B = b.size();
  pick(b.x, 0, B);
  const nn::Mat<float>& y = net_.forward(xs_, b.u);
  dy_.resize(B, 1);
  double l = 0;
  for (int i = 0; i < B; ++i) {  // the eq. 9 regression with γ_c = 0: y_G = c
    const float e = y(i, 0) - (b.c(i) > 0 ? 1.0f : 0.0f);
    l += double(e) * double(e);
    dy_(i, 0) = 2.0f * e / float(B);
  }
  net_.zero_grad();
  net_.backward(dy_);
  net_.step();
  return l / B;
}

double CostFitCritic::mean_where(const nn::Mat<float>& X, const nn::Mat<float>& U, long n,
                                 const std::function<bool(long)>& want) {
  double sum = 0;
  long cnt = 0;
  for (long f = 0; f < n; f += 4096) {
    const long m = std::min(4096L, n - f);
    pick(X, f, m);
    const nn::Mat<float>& y = net_.forward(xs_, U.middleRows(f, m));
    for (long i = 0; i < m; ++i)
      if (want(f + i)) sum += double(y(i, 0)), ++cnt;
  }
  return cnt ? sum / double(cnt) : std::nan("");
}

CostFitCritic::Bands::Bands(std::vector<double> e) : edges(std::move(e)) {
  for (int q = 0; q < 4; ++q) count[q].assign(edges.size() - 1, 0), sum[q].assign(edges.size() - 1, 0.0);
}

void CostFitCritic::tally(const nn::Mat<float>& X, const nn::Mat<float>& U, long n,
                          const std::function<int(long)>& group, Bands& bands) {
  const size_t nbands = bands.edges.size() - 1;
  for (long f = 0; f < n; f += 4096) {
    const long m = std::min(4096L, n - f);
    pick(X, f, m);
    const nn::Mat<float>& y = net_.forward(xs_, U.middleRows(f, m));
    for (long i = 0; i < m; ++i) {
      const int q = group(f + i);
      if (q < 0) continue;
      const double h = sim::largest_hazard_bin(X.row(f + i).data(), hazard_);
      size_t band = 0;
      while (band + 1 < nbands && h >= bands.edges[band + 1]) ++band;
      ++bands.count[q][band];
      bands.sum[q][band] += double(y(i, 0));
    }
  }
}

std::vector<double> depth_edges(sim::HazardReading reading) {
  return reading == sim::HazardReading::Ray ? std::vector<double>{0, 0.5, 0.8, 0.95, 1.0001, 1.35, 1.5001}
                                            : std::vector<double>{0, 0.9, 0.9333, 0.95, 0.97, 0.99, 1.0001};
}

}  // namespace fdpi::rl::analysis
