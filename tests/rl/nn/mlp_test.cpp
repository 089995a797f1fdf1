// MLP forward/backward against finite differences; Adam, clipping and Polyak against
// hand-computed values. (No allocation in repeated passes: tests_alloc, with a counting
// allocator — Eigen's no-malloc guard in one test file was not reliable: the linker may keep
// another file's unguarded copy of Eigen's inline code.)
#include "rl/nn/mlp.hpp"

#include <doctest/doctest.h>

#include "rl/nn/adam.hpp"

#include <cmath>

using namespace fdpi::rl::nn;
using fdpi::sim::Rng;

namespace {
Mat<double> random_mat(Rng& rng, int r, int c) {
  Mat<double> m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(-1.0, 1.0);
  return m;
}
// L = Σ Y ⊙ C, so dL/dY = C
double loss(Mlp<double>& net, const Mat<double>& X, const Mat<double>& C) {
  return net.forward(X).cwiseProduct(C).sum();
}
}  // namespace

TEST_CASE("MLP gradients w.r.t. every parameter and the input match central differences") {
  Rng rng(3);
  Mlp<double> net({3, 5, 4, 2});
  net.init_truncated_normal(rng);
  for (auto& p : net.params()) p += 0.05 * rng.uniform(-1.0, 1.0);  // non-zero biases too
  const Mat<double> X = random_mat(rng, 6, 3), C = random_mat(rng, 6, 2);
  net.forward(X);
  net.zero_grad();
  Mat<double> dX;
  net.backward(C, &dX);
  const auto g = net.grads();
  const double h = 1e-6;
  for (size_t i = 0; i < net.num_params(); ++i) {
    const double p0 = net.params()[i];
    net.params()[i] = p0 + h;
    const double lp = loss(net, X, C);
    net.params()[i] = p0 - h;
    const double lm = loss(net, X, C);
    net.params()[i] = p0;
    CAPTURE(i);
    CHECK(g[i] == doctest::Approx((lp - lm) / (2 * h)).epsilon(1e-6));
  }
  for (int r = 0; r < X.rows(); ++r)
    for (int c = 0; c < X.cols(); ++c) {
      Mat<double> Xp = X, Xm = X;
      Xp(r, c) += h;
      Xm(r, c) -= h;
      CHECK(dX(r, c) == doctest::Approx((loss(net, Xp, C) - loss(net, Xm, C)) / (2 * h)).epsilon(1e-6));
    }
}

TEST_CASE("MLP forward equals the hand-computed two-layer value") {
  Mlp<double> net({2, 2, 1});
  // W0 = [[1, -1], [2, 0.5]], b0 = [0.5, -3]; W1 = [[2], [-1]], b1 = [0.25]
  net.W(0) << 1, -1, 2, 0.5;
  net.b(0) << 0.5, -3;
  net.W(1) << 2, -1;
  net.b(1) << 0.25;
  Mat<double> X(1, 2);
  X << 1, 2;
  // z0 = [1 + 4 + 0.5, -1 + 1 - 3] = [5.5, -3] → relu [5.5, 0] → y = 11 + 0.25
  CHECK(net.forward(X)(0, 0) == doctest::Approx(11.25));
}

TEST_CASE("truncated-normal init: within ±2/√fan_in, zero biases, truncated spread") {
  Rng rng(9);
  Mlp<double> net({400, 300, 1});
  net.init_truncated_normal(rng);
  const double sd = 1.0 / 20.0;
  const auto w = net.W(0);
  CHECK(w.maxCoeff() <= 2 * sd);
  CHECK(w.minCoeff() >= -2 * sd);
  const double var = w.array().square().mean();
  // variance of N(0,1) truncated at ±2 is 0.7737
  CHECK(var / (sd * sd) == doctest::Approx(0.7737).epsilon(0.01));
  CHECK(net.b(0).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("Adam after global-norm clipping at 40: two steps against hand-computed values") {
  AdamConfig cfg;
  cfg.lr = 0.1;
  Adam<double> opt(2, cfg);
  double p[2] = {1.0, -1.0};
  const double g1[2] = {30, 40};  // norm 50 → clipped to (24, 32)
  CHECK(opt.step(p, g1) == doctest::Approx(50.0));
  CHECK(p[0] == doctest::Approx(0.9000000000416667).epsilon(1e-12));
  CHECK(p[1] == doctest::Approx(-1.09999999996875).epsilon(1e-12));
  const double g2[2] = {3, 4};  // norm 5: not clipped
  opt.step(p, g2);
  CHECK(p[0] == doctest::Approx(0.8242776852315266).epsilon(1e-12));
  CHECK(p[1] == doctest::Approx(-1.1757223147899616).epsilon(1e-12));
}

TEST_CASE("Polyak update") {
  std::vector<float> target = {1.f, 2.f}, source = {3.f, -2.f};
  polyak(target, source, 0.005);
  CHECK(target[0] == doctest::Approx(0.005 * 3 + 0.995 * 1));
  CHECK(target[1] == doctest::Approx(0.005 * -2 + 0.995 * 2));
}

TEST_CASE("Adam: a moment whose gradient stops decays to exactly 0, never into the subnormals") {
  // entry 0 gets one gradient, then none (a dead unit); entry 1 a gradient every step.
  // Without the flush m[0] would stop at the smallest subnormal (0.9·2^-149 rounds back up).
  AdamConfig cfg;
  cfg.lr = 1e-3;
  Adam<float> opt(2, cfg);
  float p[2] = {0.5f, -0.5f};
  const float g1[2] = {1.f, 1.f}, g0[2] = {0.f, 1.f};
  opt.step(p, g1);
  const float p0_after_first = p[0];
  int subnormal = 0, zero_from = -1;
  for (int t = 0; t < 2000; ++t) {
    const float p0 = p[0];
    opt.step(p, g0);
    for (int i = 0; i < 2; ++i)
      subnormal += std::fpclassify(opt.first_moment()(i)) == FP_SUBNORMAL ||
                   std::fpclassify(opt.second_moment()(i)) == FP_SUBNORMAL;
    if (zero_from < 0 && opt.first_moment()(0) == 0.f) zero_from = t;
    if (zero_from >= 0) CHECK(p[0] == p0);  // a zero moment moves nothing
  }
  CHECK(subnormal == 0);
  // after step t of the loop m[0] = 0.1·0.9^(t+1): below FLT_MIN (1.1755e-38) once
  // t + 1 > ln(1.1755e-37)/ln(0.9) = 807.08, i.e. from t = 807 on
  CHECK(zero_from == 807);
  CHECK(opt.first_moment()(0) == 0.f);
  CHECK(opt.second_moment()(0) > 0.f);  // v[0] = 1e-3·0.999^k is still normal after 2000 steps
  CHECK(p[0] < p0_after_first);        // the decaying momentum kept moving it down until then
  CHECK(opt.first_moment()(1) == doctest::Approx(1.0).epsilon(1e-6));
}
