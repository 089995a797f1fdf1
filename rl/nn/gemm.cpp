// libxsmm behind the engine's two row-major forms (see gemm.hpp). libxsmm is column-major:
// a row-major m×n matrix with row stride ld is its column-major n×m transpose with the same
// leading dimension, so row-major C = A·B is column-major Cᵀ = Bᵀ·Aᵀ with the operands
// swapped, and C = Aᵀ·B is Cᵀ = Bᵀ·A, the second operand transposed (TRANS_B).
#include "rl/nn/gemm.hpp"

#include <libxsmm.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace fdpi::rl::nn::gemm {
namespace {

std::atomic<std::size_t> g_fallbacks{0};

// Blocks of at most 11 rows × 16 columns go to the reference loop: there libxsmm's AVX-512
// kernels (one vector of C per row, few rows) split each k-chain over several accumulators,
// which changes the rounding (measured: every shape with 2 ≤ columns ≤ 16 and rows ≤ 11
// differs somewhere, for k ≥ 2; nothing outside). These are the acting passes' output
// layers (a few rows × 2·act columns): at most 11·16·256 multiply-adds.
constexpr int kSmallRows = 11, kSmallCols = 16;

template <typename S>
struct Kernel;
template <>
struct Kernel<float> {
  using Fn = libxsmm_smmfunction;
  static Fn get(int M, int N, int K, int lda, int ldb, int ldc, bool beta1, bool trans_b) {
    const libxsmm_blasint m = M, n = N, k = K, la = lda, lb = ldb, lc = ldc;
    const float alpha = 1.f, beta = beta1 ? 1.f : 0.f;
    const int flags = trans_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
    const int prefetch = LIBXSMM_GEMM_PREFETCH_NONE;
    return libxsmm_smmdispatch(m, n, k, &la, &lb, &lc, &alpha, &beta, &flags, &prefetch);
  }
};
template <>
struct Kernel<double> {
  using Fn = libxsmm_dmmfunction;
  static Fn get(int M, int N, int K, int lda, int ldb, int ldc, bool beta1, bool trans_b) {
    const libxsmm_blasint m = M, n = N, k = K, la = lda, lb = ldb, lc = ldc;
    const double alpha = 1.0, beta = beta1 ? 1.0 : 0.0;
    const int flags = trans_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
    const int prefetch = LIBXSMM_GEMM_PREFETCH_NONE;
    return libxsmm_dmmdispatch(m, n, k, &la, &lb, &lc, &alpha, &beta, &flags, &prefetch);
  }
};

template <typename S>
S fma_(S a, S b, S c) {
  if constexpr (std::is_same_v<S, float>)
    return std::fmaf(a, b, c);
  else
    return std::fma(a, b, c);
}

// row-major C (m×n) (+)= op(A)·B by blocks; trans_a: A is stored k×m
template <typename S>
void run(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate, bool trans_a) {
  if (m <= 0 || n <= 0) return;
  if (k <= 0) {
    if (!accumulate)
      for (int i = 0; i < m; ++i) std::fill(C + std::size_t(i) * ldc, C + std::size_t(i) * ldc + n, S(0));
    return;
  }
  for (int i0 = 0; i0 < m; i0 += kBlock) {
    const int mb = std::min(kBlock, m - i0);
    for (int j0 = 0; j0 < n; j0 += kBlock) {
      const int nb = std::min(kBlock, n - j0);
      S* c = C + std::size_t(i0) * ldc + j0;
      for (int p0 = 0; p0 < k; p0 += kBlock) {
        const int kb = std::min(kBlock, k - p0);
        const bool beta1 = accumulate || p0 > 0;
        const S* a = trans_a ? A + std::size_t(p0) * lda + i0 : A + std::size_t(i0) * lda + p0;
        const S* b = B + std::size_t(p0) * ldb + j0;
        // column-major: c' (nb × mb) = b' (nb × kb) · op(a')
        if (!(nb <= kSmallCols && mb <= kSmallRows)) {
          auto fn = Kernel<S>::get(nb, mb, kb, ldb, lda, ldc, beta1, trans_a);
          if (fn) {
            fn(b, a, c);
            continue;
          }
          ++g_fallbacks;
        }
        if (trans_a)
          reference_tn(mb, nb, kb, a, lda, b, ldb, c, ldc, beta1);
        else
          reference_nn(mb, nb, kb, a, lda, b, ldb, c, ldc, beta1);
      }
    }
  }
}

}  // namespace

template <typename S>
void reference_nn(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate) {
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      S c = accumulate ? C[std::size_t(i) * ldc + j] : S(0);
      for (int p = 0; p < k; ++p) c = fma_(A[std::size_t(i) * lda + p], B[std::size_t(p) * ldb + j], c);
      C[std::size_t(i) * ldc + j] = c;
    }
}
template <typename S>
void reference_tn(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate) {
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      S c = accumulate ? C[std::size_t(i) * ldc + j] : S(0);
      for (int p = 0; p < k; ++p) c = fma_(A[std::size_t(p) * lda + i], B[std::size_t(p) * ldb + j], c);
      C[std::size_t(i) * ldc + j] = c;
    }
}
template void reference_nn<float>(int, int, int, const float*, int, const float*, int, float*, int, bool);
template void reference_nn<double>(int, int, int, const double*, int, const double*, int, double*, int, bool);
template void reference_tn<float>(int, int, int, const float*, int, const float*, int, float*, int, bool);
template void reference_tn<double>(int, int, int, const double*, int, const double*, int, double*, int, bool);

void nn(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate) {
  run(m, n, k, A, lda, B, ldb, C, ldc, accumulate, false);
}
void nn(int m, int n, int k, const double* A, int lda, const double* B, int ldb, double* C, int ldc, bool accumulate) {
  run(m, n, k, A, lda, B, ldb, C, ldc, accumulate, false);
}
void tn(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate) {
  run(m, n, k, A, lda, B, ldb, C, ldc, accumulate, true);
}
void tn(int m, int n, int k, const double* A, int lda, const double* B, int ldb, double* C, int ldc, bool accumulate) {
  run(m, n, k, A, lda, B, ldb, C, ldc, accumulate, true);
}

// row-major in (m×n) is column-major n×m: libxsmm_otrans(out, in, size, rows, cols, ldi, ldo)
void transpose(int m, int n, const float* in, int ldi, float* out, int ldo) {
  if (m > 0 && n > 0) libxsmm_otrans(out, in, sizeof(float), n, m, ldi, ldo);
}
void transpose(int m, int n, const double* in, int ldi, double* out, int ldo) {
  if (m > 0 && n > 0) libxsmm_otrans(out, in, sizeof(double), n, m, ldi, ldo);
}

std::size_t fallbacks() { return g_fallbacks.load(); }
const char* target_arch() { return libxsmm_get_target_arch(); }

}  // namespace fdpi::rl::nn::gemm
