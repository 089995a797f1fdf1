#include "rl/analysis/random_walk.hpp"

#include <cmath>
#include <stdexcept>

#include "sim/core/rng.hpp"

namespace fdpi::rl::analysis {

WalkClosedForm walk_closed_form(double p, int L) {
  if (!(p > 0.5 && p <= 1) || L < 1) throw std::invalid_argument("random walk: needs 0.5 < p <= 1 and L >= 1");
  WalkClosedForm c;
  const double q = 1 - p, d = 2 * p - 1;
  c.mu_m = 1 / d;
  c.var_m = 4 * p * q / (d * d * d);
  c.mu_n = L * c.mu_m;
  c.var_n_paper = double(L) * L * c.var_m;
  c.var_n_sum = L * c.var_m;
  c.r = 1 / c.mu_n;
  c.var_of_r_paper = 4 * p * q / d / (c.r * c.r);
  c.var_of_r_sum = 4 * p * q / (d * d) / c.r;
  return c;
}

namespace {
// steps from x = 0 to the first visit of L, cut at max_steps
long first_violation(sim::Rng& rng, double p, int L, long max_steps) {
  long x = 0, n = 0;
  while (x < L && n < max_steps) {
    x += rng.uniform() < p ? 1 : -1;
    ++n;
  }
  return n;
}
}  // namespace

WalkSample simulate_walk(double p, int L, long samples, long continuous_steps, uint64_t seed, long max_steps,
                         long& cut) {
  if (samples < 2) throw std::invalid_argument("random walk: needs at least 2 samples");
  sim::Rng rng(seed);
  WalkSample w;
  w.samples = samples;
  cut = 0;
  // Welford for the mean and the second moment about the mean, then the fourth moment in a
  // second pass over the stored values (needed for the variance's standard error)
  std::vector<double> n(static_cast<size_t>(samples));
  double mean = 0, m2 = 0;
  for (long i = 0; i < samples; ++i) {
    const long k = first_violation(rng, p, L, max_steps);
    if (k >= max_steps) ++cut;
    n[size_t(i)] = double(k);
    const double delta = double(k) - mean;
    mean += delta / double(i + 1);
    m2 += delta * (double(k) - mean);
  }
  double m4 = 0;
  for (double k : n) m4 += std::pow(k - mean, 4);
  m4 /= double(samples);
  const double var_pop = m2 / double(samples);
  w.mean = mean;
  w.var = m2 / double(samples - 1);
  w.se_mean = std::sqrt(w.var / double(samples));
  w.se_var = std::sqrt(std::max(0.0, (m4 - var_pop * var_pop)) / double(samples));
  // continuous sampling: the walk is reset to 0 at every violation
  long x = 0, violations = 0;
  for (long t = 0; t < continuous_steps; ++t) {
    x += rng.uniform() < p ? 1 : -1;
    if (x >= L) {
      ++violations;
      x = 0;
    }
  }
  w.steps = continuous_steps;
  w.r_continuous = continuous_steps ? double(violations) / double(continuous_steps) : 0;
  return w;
}

double walk_cdf(double p, int L, double gamma) {
  const double q = 1 - p;
  if (q == 0) return std::pow(gamma, L);
  const double phi = (1 - std::sqrt(1 - 4 * p * q * gamma * gamma)) / (2 * q * gamma);
  return std::pow(phi, L);
}

McError mc_relative_error(double p, int L, double gamma, int K, int repetitions, uint64_t seed) {
  const WalkClosedForm c = walk_closed_form(p, L);
  const double F = walk_cdf(p, L, gamma);
  sim::Rng rng(seed);
  double err = 0;
  for (int rep = 0; rep < repetitions; ++rep) {
    double f = 0;
    for (int k = 0; k < K; ++k) f += std::pow(gamma, double(first_violation(rng, p, L, 1L << 40)));
    f /= K;
    err += std::abs(f - F) / F;
  }
  McError e;
  e.measured = err / repetitions;
  const double lg = std::abs(std::log(gamma)), sd = std::sqrt(c.var_n_sum), var = c.var_n_sum;
  e.bound_appendix = lg * sd / std::sqrt(double(K)) + lg * lg * var / std::pow(gamma, c.mu_n);
  e.bound_eq7 = lg * var / std::sqrt(double(K)) + lg * lg * var / std::pow(gamma, c.mu_n);
  return e;
}

}  // namespace fdpi::rl::analysis
