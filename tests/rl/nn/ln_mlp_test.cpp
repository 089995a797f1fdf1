// FCSRL's LayerNorm/SiLU MLP and AvgL1Norm: invariants, hand values, gradients against
// finite differences, and independent tapes.
#include <doctest/doctest.h>

#include <cmath>

#include "rl/nn/ln_mlp.hpp"
#include "tests/rl/grad_check.hpp"

using namespace fdpi::rl::nn;
using M = Mat<double>;

namespace {
M random(int r, int c, uint64_t seed) {
  fdpi::sim::Rng g(seed);
  M m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = g.uniform(-1, 1);
  return m;
}
}  // namespace

TEST_CASE("LnMlp by hand: LayerNorm then SiLU on one hidden layer") {
  LnMlp<double> net({2, 3, 1});
  net.W(0) << 1, 0, 2, 0, 1, -1;  // z = (x0, x1, 2x0 − x1)
  net.gain(0) << 1, 2, 1;
  net.shift(0) << 0, 0, 0.5;
  net.W(1) << 1, 1, 1;
  net.bias() << 0.25;
  M x(1, 2);
  x << 1, 1;  // z = (1, 1, 1): zero variance → n̂ = 0, y = shift
  const double silu_half = 0.5 / (1 + std::exp(-0.5));
  CHECK(net.forward(x)(0, 0) == doctest::Approx(silu_half + 0.25));
  x << 2, -1;  // z = (2, −1, 5): μ = 2, σ² = 6
  const double s = 1 / std::sqrt(6 + 1e-5);
  const double y[3] = {0, 2 * (-3 * s), 3 * s + 0.5};
  double expect = 0.25;
  for (double v : y) expect += v / (1 + std::exp(-v));
  CHECK(net.forward(x)(0, 0) == doctest::Approx(expect).epsilon(1e-12));
}

TEST_CASE("LnMlp gradients (parameters and input) match finite differences") {
  for (bool bias : {true, false}) {
    LnMlp<double> net({3, 6, 5, 2}, bias);
    fdpi::sim::Rng rng(1);
    net.init_torch_default(rng);
    for (int l = 0; l < 2; ++l)  // non-trivial gains and shifts
      for (int k = 0; k < net.gain(l).size(); ++k) net.gain(l)(k) = rng.uniform(0.5, 1.5), net.shift(l)(k) = rng.uniform(-0.3, 0.3);
    const M X = random(4, 3, 2), G = random(4, 2, 3);
    auto loss = [&] { return (net.forward(X).array() * G.array()).sum(); };
    net.forward(X);
    net.zero_grad();
    M dX;
    net.backward(G, &dX);
    const auto g = net.grads();
    fdpi::test::check_grad(net.params(), g, loss, 1e-6);
    M Xp = X;
    fdpi::test::check_grad(Xp.data(), dX.data(), size_t(X.size()),
                           [&] { return (net.forward(Xp).array() * G.array()).sum(); }, 1e-6);
  }
}

TEST_CASE("LnMlp tapes: two forwards at one batch size keep separate records") {
  LnMlp<double> net({3, 4, 2});
  fdpi::sim::Rng rng(4);
  net.init_torch_default(rng);
  const M A = random(5, 3, 5), B = random(5, 3, 6), G = random(5, 2, 7);
  // gradient of Σ G⊙f(A) alone
  net.forward(A);
  net.zero_grad();
  net.backward(G, nullptr);
  const auto ga = net.grads();
  // the same after a forward of B on another tape
  net.forward(A, 0);
  net.forward(B, 1);
  net.zero_grad();
  net.backward(G, nullptr, 0);
  CHECK(net.grads() == ga);
  CHECK(net.output(5, 1) == net.forward(B, 3));
  CHECK_THROWS_AS(net.backward(G, nullptr, 9), std::logic_error);
}

TEST_CASE("AvgL1Norm: rows scaled to mean |v| = 1, gradient against finite differences") {
  AvgL1Norm<double> n;
  const M V = random(3, 5, 8), G = random(3, 5, 9);
  M Y(3, 5), dV(3, 5);
  n.forward(V, Y);
  for (int i = 0; i < 3; ++i) CHECK(Y.row(i).cwiseAbs().mean() == doctest::Approx(1.0));
  n.backward(V, G, dV);
  M Vp = V, Yp(3, 5);
  AvgL1Norm<double> m;
  fdpi::test::check_grad(Vp.data(), dV.data(), size_t(V.size()), [&] {
    m.forward(Vp, Yp);
    return (Yp.array() * G.array()).sum();
  }, 1e-6);
  // a zero row: divided by the floor 1e-8
  M Z = M::Zero(1, 4), YZ(1, 4);
  n.forward(Z, YZ);
  CHECK(YZ.isZero());
  CHECK(n.m(0) == 1e-8);
}
