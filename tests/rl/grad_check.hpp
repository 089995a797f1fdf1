// Central-difference gradient check shared by the learner tests (double precision).
#pragma once
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "rl/nn/mlp.hpp"

namespace fdpi::test {

// loss() differentiated by central differences (h = 1e-6) w.r.t. each of the n entries of p,
// against the analytic g: fails where |fd − g| > tol·max(1, |fd|), and when g is all zero
// (a check that could not fail)
inline void check_grad(double* p, const double* g, size_t n, const std::function<double()>& loss, double tol = 1e-5) {
  const double h = 1e-6;
  int bad = 0;
  double norm = 0;
  for (size_t i = 0; i < n; ++i) {
    const double p0 = p[i];
    p[i] = p0 + h;
    const double lp = loss();
    p[i] = p0 - h;
    const double lm = loss();
    p[i] = p0;
    const double fd = (lp - lm) / (2 * h);
    if (std::abs(fd - g[i]) > tol * std::max(1.0, std::abs(fd)))
      if (bad++ < 5) MESSAGE("entry " << i << ": analytic " << g[i] << " vs fd " << fd);
    norm += g[i] * g[i];
  }
  CHECK(bad == 0);
  CHECK(norm > 1e-14);
}

inline void check_grad(rl::nn::ParamVec<double>& p, const rl::nn::ParamVec<double>& g,
                       const std::function<double()>& loss, double tol = 1e-5) {
  REQUIRE(p.size() == g.size());
  check_grad(p.data(), g.data(), p.size(), loss, tol);
}

}  // namespace fdpi::test
