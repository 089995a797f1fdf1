// The GEMM engine against its reference, bit for bit: every element one fma chain over k in
// order (gemm.hpp). Odd shapes around the kernel block (1, 7, 62, 255, 256, 257), both forms,
// assign and accumulate, row strides wider than the matrices, float and double.
#include "rl/nn/gemm.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <tuple>
#include <vector>

#include "sim/core/rng.hpp"

namespace g = fdpi::rl::nn::gemm;

namespace {
template <typename S>
std::vector<S> random(fdpi::sim::Rng& rng, std::size_t n) {
  std::vector<S> v(n);
  for (auto& x : v) x = S(rng.uniform(-1.0, 1.0));
  return v;
}
template <typename S>
bool same_bits(const std::vector<S>& a, const std::vector<S>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(S)) == 0;
}

template <typename S>
void check_shapes() {
  fdpi::sim::Rng rng(11);
  const int sizes[] = {1, 7, 62, 255, 256, 257};
  for (int m : sizes)
    for (int n : sizes)
      for (int k : sizes) {
        if (long(m) * n * k > 4'000'000 && !(m == 257 && n == 257 && k == 257)) continue;  // keep the reference loop quick
        CAPTURE(m);
        CAPTURE(n);
        CAPTURE(k);
        const int pad = 3;  // row strides wider than the rows
        for (bool acc : {false, true}) {
          CAPTURE(acc);
          // nn: A m×k, B k×n
          auto A = random<S>(rng, std::size_t(m) * (k + pad)), B = random<S>(rng, std::size_t(k) * (n + pad));
          auto C0 = random<S>(rng, std::size_t(m) * (n + pad));
          auto C1 = C0, C2 = C0;
          g::nn(m, n, k, A.data(), k + pad, B.data(), n + pad, C1.data(), n + pad, acc);
          g::reference_nn(m, n, k, A.data(), k + pad, B.data(), n + pad, C2.data(), n + pad, acc);
          CHECK(same_bits(C1, C2));
          // tn: A stored k×m
          auto At = random<S>(rng, std::size_t(k) * (m + pad));
          C1 = C0, C2 = C0;
          g::tn(m, n, k, At.data(), m + pad, B.data(), n + pad, C1.data(), n + pad, acc);
          g::reference_tn(m, n, k, At.data(), m + pad, B.data(), n + pad, C2.data(), n + pad, acc);
          CHECK(same_bits(C1, C2));
        }
      }
}
}  // namespace

TEST_CASE("gemm: the reference loop is the product it claims (hand-computed 2×2·2×3)") {
  const float A[] = {1, 2, 3, 4}, B[] = {5, 6, 7, 8, 9, 10};
  float C[6];
  g::reference_nn(2, 3, 2, A, 2, B, 3, C, 3, false);
  const float want[] = {21, 24, 27, 47, 54, 61};
  for (int i = 0; i < 6; ++i) CHECK(C[i] == want[i]);
  // tn with A = [[1,2],[3,4]] stored k×m: Aᵀ = [[1,3],[2,4]]
  g::reference_tn(2, 3, 2, A, 2, B, 3, C, 3, false);
  const float want_t[] = {29, 33, 37, 42, 48, 54};
  for (int i = 0; i < 6; ++i) CHECK(C[i] == want_t[i]);
  // the chain is fused: −1 + (1 + 2⁻²³)(1 − 2⁻²³) is −2⁻⁴⁶ exactly, where a rounded product gives 0
  const float a[] = {-1.f, 1.f + 0x1p-23f}, b[] = {1.f, 1.f - 0x1p-23f};
  float c = 1.f;
  g::reference_nn(1, 1, 2, a, 2, b, 1, &c, 1, false);
  CHECK(c == -0x1p-46f);
  c = 0.25f;
  g::reference_nn(1, 1, 2, a, 2, b, 1, &c, 1, true);  // accumulate: the chain starts from C
  CHECK(c == 0.25f);  // 0.25 − 1 + (1 − 2⁻⁴⁶), rounded once
}

TEST_CASE("gemm: libxsmm's kernels equal the fma-chain reference bit for bit (float)") {
  check_shapes<float>();
  CHECK(g::fallbacks() == 0);
}

TEST_CASE("gemm: libxsmm's kernels equal the fma-chain reference bit for bit (double)") { check_shapes<double>(); }

TEST_CASE("gemm: every small shape (1-20 rows x 1-40 columns) equals the reference bit for bit") {
  // the region where libxsmm's kernels split the k-chain (rows <= 11, columns <= 16) and its
  // neighbourhood, at several depths
  fdpi::sim::Rng rng(5);
  for (int k : {1, 2, 3, 7, 62, 256})
    for (int m = 1; m <= 20; ++m)
      for (int n = 1; n <= 40; ++n) {
        auto A = random<float>(rng, std::size_t(m) * k), B = random<float>(rng, std::size_t(k) * n);
        std::vector<float> C1(std::size_t(m) * n), C2(C1.size());
        g::nn(m, n, k, A.data(), k, B.data(), n, C1.data(), n, false);
        g::reference_nn(m, n, k, A.data(), k, B.data(), n, C2.data(), n, false);
        if (!same_bits(C1, C2)) FAIL_CHECK("nn differs at m=" << m << " n=" << n << " k=" << k);
        auto At = random<float>(rng, std::size_t(k) * m);
        g::tn(m, n, k, At.data(), m, B.data(), n, C1.data(), n, false);
        g::reference_tn(m, n, k, At.data(), m, B.data(), n, C2.data(), n, false);
        if (!same_bits(C1, C2)) FAIL_CHECK("tn differs at m=" << m << " n=" << n << " k=" << k);
      }
}

TEST_CASE("gemm: transpose") {
  fdpi::sim::Rng rng(3);
  for (auto [m, n] : {std::pair{1, 1}, std::pair{7, 62}, std::pair{256, 257}}) {
    auto in = random<float>(rng, std::size_t(m) * (n + 2));
    std::vector<float> out(std::size_t(n) * (m + 1), -7.f);
    g::transpose(m, n, in.data(), n + 2, out.data(), m + 1);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < n; ++j) REQUIRE(out[std::size_t(j) * (m + 1) + i] == in[std::size_t(i) * (n + 2) + j]);
    for (int j = 0; j < n; ++j) CHECK(out[std::size_t(j) * (m + 1) + m] == -7.f);  // the padding is left alone
  }
}

// ---- bf16 -------------------------------------------------------------------------------

TEST_CASE("bf16: rounding to nearest even, by hand") {
  CHECK(g::to_bf16(1.0f) == 0x3f80);
  CHECK(g::from_bf16(0x3f80) == 1.0f);
  // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties to even (1)
  CHECK(g::to_bf16(1.0f + 0x1p-8f) == 0x3f80);
  // 1 + 3·2^-8 is halfway between 1 + 2^-7 and 1 + 2^-6: ties to even (1 + 2^-6)
  CHECK(g::from_bf16(g::to_bf16(1.0f + 3 * 0x1p-8f)) == 1.0f + 0x1p-6f);
  CHECK(g::from_bf16(g::to_bf16(1.0f + 0x1p-8f + 0x1p-20f)) == 1.0f + 0x1p-7f);  // above halfway: up
  CHECK(g::from_bf16(g::to_bf16(-2.5f)) == -2.5f);
  CHECK(std::isnan(g::from_bf16(g::to_bf16(std::nanf("")))));
}

namespace {
// C = op(A)·op(B) in double from bf16-rounded operands (the exact products the kernels sum),
// and the bound Σ|a||b| per element
struct Ref {
  std::vector<double> c, mag;
};
Ref bf16_reference(int m, int n, int k, const std::vector<float>& A, bool at, const std::vector<float>& B, bool bt,
                   const std::vector<float>& C0, bool acc) {
  Ref r{std::vector<double>(std::size_t(m) * n), std::vector<double>(std::size_t(m) * n)};
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      double c = acc ? C0[std::size_t(i) * n + j] : 0, mag = std::abs(c);
      for (int p = 0; p < k; ++p) {
        const double a = g::from_bf16(g::to_bf16(at ? A[std::size_t(p) * m + i] : A[std::size_t(i) * k + p]));
        const double b = g::from_bf16(g::to_bf16(bt ? B[std::size_t(j) * k + p] : B[std::size_t(p) * n + j]));
        c += a * b;
        mag += std::abs(a * b);
      }
      r.c[std::size_t(i) * n + j] = c;
      r.mag[std::size_t(i) * n + j] = mag;
    }
  return r;
}
}  // namespace

TEST_CASE("bf16: nn, nn with B transposed, and tn against the double product of the rounded operands") {
  if (!g::bf16_supported()) {
    MESSAGE("no AVX512-BF16 on this CPU: the bf16 kernels are not tested here");
    return;
  }
  fdpi::sim::Rng rng(21);
  const int sizes[] = {1, 7, 62, 255, 256, 257};
  double worst = 0, worst_fp32 = 0;
  for (int m : sizes)
    for (int n : sizes)
      for (int k : {1, 7, 23, 62, 256, 257}) {
        if (long(m) * n * k > 3'000'000) continue;
        CAPTURE(m);
        CAPTURE(n);
        CAPTURE(k);
        for (int form = 0; form < 3; ++form) {
          CAPTURE(form);
          const bool acc = (m + n + k + form) % 2 == 0;
          auto A = random<float>(rng, std::size_t(m) * k), B = random<float>(rng, std::size_t(k) * n);
          auto C = random<float>(rng, std::size_t(m) * n);
          const auto C0 = C;
          Ref r;
          if (form == 0) g::nn_bf16(m, n, k, A.data(), k, B.data(), n, C.data(), n, acc), r = bf16_reference(m, n, k, A, false, B, false, C0, acc);
          if (form == 1) g::nn_bf16(m, n, k, A.data(), k, B.data(), k, C.data(), n, acc, true), r = bf16_reference(m, n, k, A, false, B, true, C0, acc);
          if (form == 2) g::tn_bf16(m, n, k, A.data(), m, B.data(), n, C.data(), n, acc), r = bf16_reference(m, n, k, A, true, B, false, C0, acc);
          for (std::size_t i = 0; i < C.size(); ++i) {
            // fp32 accumulation of exact bf16 products: within a few units of 2^-24 of Σ|a b| per term
            const double err = std::abs(double(C[i]) - r.c[i]) / (r.mag[i] + 1e-30);
            worst = std::max(worst, err);
            if (err > double(k + 2) * 0x1p-23) FAIL_CHECK("element " << i << ": " << C[i] << " vs " << r.c[i]);
          }
          // against the unrounded fp32 product: bf16 keeps 8 significant bits, so each operand moves
          // by at most 2^-8 relative and each product by at most 2^-7
          if (form == 0) {
            std::vector<float> F = C0;
            g::reference_nn(m, n, k, A.data(), k, B.data(), n, F.data(), n, acc);
            for (std::size_t i = 0; i < C.size(); ++i) {
              const double err = std::abs(double(C[i]) - double(F[i])) / (r.mag[i] + 1e-30);
              worst_fp32 = std::max(worst_fp32, err);
              CHECK(err <= 2 * 0x1p-8);
            }
          }
        }
      }
  MESSAGE("worst error relative to sum |a b|: " << worst << " against the rounded operands, " << worst_fp32
                                                << " against fp32");
  CHECK(g::fallbacks() == 0);
}

TEST_CASE("gemm: a team of threads splits the rows and gives the same bits") {
  fdpi::sim::Rng rng(31);
  for (auto [m, n, k] : {std::tuple{256, 256, 256}, std::tuple{257, 4, 256}, std::tuple{62, 256, 256}, std::tuple{255, 255, 62}}) {
    CAPTURE(m);
    auto A = random<float>(rng, std::size_t(m) * k), At = random<float>(rng, std::size_t(k) * m);
    auto B = random<float>(rng, std::size_t(k) * n), C0 = random<float>(rng, std::size_t(m) * n);
    auto C1 = C0, C2 = C0, D1 = C0, D2 = C0;
    g::nn(m, n, k, A.data(), k, B.data(), n, C1.data(), n, false);
    g::tn(m, n, k, At.data(), m, B.data(), n, D1.data(), n, true);
    const std::size_t before = g::splits();
    {
      g::ThreadsScope team(2);
      CHECK(g::threads() == 2);
      g::nn(m, n, k, A.data(), k, B.data(), n, C2.data(), n, false);
      g::tn(m, n, k, At.data(), m, B.data(), n, D2.data(), n, true);
    }
    if (long(m) * n * k >= 1'000'000) CHECK(g::splits() == before + 2);  // the team did split them
    CHECK(g::threads() == 1);
    CHECK(same_bits(C1, C2));
    CHECK(same_bits(D1, D2));
  }
}
