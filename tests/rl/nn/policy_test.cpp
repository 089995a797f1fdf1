// Squashed Gaussian: log-prob against the change-of-variables density, gradients through
// the sample; closed-form KL against Monte Carlo.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "rl/nn/policy.hpp"

using namespace fdpi::rl::nn;
using fdpi::sim::Rng;

TEST_CASE("log π(u|x) equals log[N(atanh u; μ, σ)/(1 − u²)], and the density integrates to 1") {
  Rng rng(1);
  SquashedGaussianPolicy<double> pi(2, 1, {4});
  pi.net().init_truncated_normal(rng);
  Mat<double> X(1, 2);
  X << 0.3, -0.7;
  Mat<double> eps(1, 1);
  for (double e : {-2.5, -0.3, 0.0, 0.8, 3.0}) {
    eps(0, 0) = e;
    pi.sample(X, eps);
    const double mu = pi.mean()(0, 0), sd = std::exp(pi.log_std()(0, 0));
    const double u = pi.action()(0, 0), z = std::atanh(u);
    const double dens = std::exp(-0.5 * std::pow((z - mu) / sd, 2)) / (sd * std::sqrt(2 * std::numbers::pi)) /
                        (1 - u * u);
    CHECK(pi.log_prob()(0) == doctest::Approx(std::log(dens)).epsilon(1e-7));
  }
  // numerical integral of the squashed density over (−1, 1)
  pi.head(X);
  const double mu = pi.mean()(0, 0), sd = std::exp(pi.log_std()(0, 0));
  double total = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double u = -1 + (k + 0.5) * 2.0 / n, z = std::atanh(u);
    total += std::exp(-0.5 * std::pow((z - mu) / sd, 2)) / (sd * std::sqrt(2 * std::numbers::pi)) / (1 - u * u) *
             (2.0 / n);
  }
  CHECK(total == doctest::Approx(1.0).epsilon(1e-3));
}

TEST_CASE("gradients through the sample: dL/du, dL/dlog π, the Gaussian and fixed-point terms") {
  Rng rng(2);
  SquashedGaussianPolicy<double> pi(3, 2, {5});
  pi.net().init_truncated_normal(rng);
  for (auto& p : pi.net().params()) p *= 1.5;
  Mat<double> X = Mat<double>::Random(4, 3), eps(4, 2), Zf = Mat<double>::Random(4, 2);
  for (Eigen::Index i = 0; i < eps.size(); ++i) eps.data()[i] = rng.normal();
  Mat<double> cu = Mat<double>::Random(4, 2), cz = Mat<double>::Random(4, 2);
  const double cl[4] = {0.3, -1.1, 0.7, 0.2}, cg[4] = {-0.4, 0.9, 0.1, 0.5}, cf[4] = {0.6, -0.2, 0.3, -0.8};
  auto loss = [&] {
    pi.sample(X, eps);
    double gauss[4], fixed[4];
    pi.gaussian_log_density(pi.pre_tanh(), gauss);
    pi.gaussian_log_density(Zf, fixed);
    double L = (pi.action().cwiseProduct(cu)).sum() + (pi.pre_tanh().cwiseProduct(cz)).sum();
    for (int i = 0; i < 4; ++i) L += cl[i] * pi.log_prob()(i) + cg[i] * gauss[i] + cf[i] * fixed[i];
    return L;
  };
  loss();
  pi.net().zero_grad();
  pi.backward(&cu, cl, &cz, cg, &Zf, cf);
  const auto g = pi.net().grads();
  const double h = 1e-6;
  for (size_t i = 0; i < g.size(); ++i) {
    const double p0 = pi.net().params()[i];
    pi.net().params()[i] = p0 + h;
    const double lp = loss();
    pi.net().params()[i] = p0 - h;
    const double lm = loss();
    pi.net().params()[i] = p0;
    CHECK(g[i] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-5));
  }
}

TEST_CASE("closed-form diagonal-Gaussian KL matches Monte Carlo") {
  const double mu1[2] = {0.3, -1.0}, ls1[2] = {-0.2, 0.4}, mu2[2] = {-0.5, 0.2}, ls2[2] = {0.1, -0.3};
  const double kl = diag_gaussian_kl(mu1, ls1, mu2, ls2, 2);
  Rng r(3);
  double mc = 0;
  const int n = 400000;
  for (int k = 0; k < n; ++k) {
    double lp1 = 0, lp2 = 0;
    for (int j = 0; j < 2; ++j) {
      const double z = mu1[j] + std::exp(ls1[j]) * r.normal();
      const double e1 = (z - mu1[j]) / std::exp(ls1[j]), e2 = (z - mu2[j]) / std::exp(ls2[j]);
      lp1 += -0.5 * e1 * e1 - ls1[j];
      lp2 += -0.5 * e2 * e2 - ls2[j];
    }
    mc += (lp1 - lp2) / n;
  }
  CHECK(mc == doctest::Approx(kl).epsilon(0.01));
  CHECK(diag_gaussian_kl(mu1, ls1, mu1, ls1, 2) == doctest::Approx(0.0));
}

TEST_CASE("resample(eps) after a sample at X gives sample(X, eps) bit for bit") {
  Rng rng(9);
  SquashedGaussianPolicy<float> pi(5, 3, {16, 16});
  pi.net().init_truncated_normal(rng);
  Mat<float> X = Mat<float>::Random(7, 5), e1(7, 3), e2(7, 3);
  for (Eigen::Index i = 0; i < e1.size(); ++i) e1.data()[i] = float(rng.normal()), e2.data()[i] = float(rng.normal());
  pi.sample(X, e2);
  const Mat<float> u = pi.action(), z = pi.pre_tanh();
  const Eigen::VectorXf lp = pi.log_prob();
  pi.sample(X, e1);
  pi.resample(e2);
  CHECK(pi.action() == u);
  CHECK(pi.pre_tanh() == z);
  CHECK(pi.log_prob() == lp);
  CHECK(pi.action() != Mat<float>(pi.action().array() * 0));  // not trivially equal
}
