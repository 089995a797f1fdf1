// libxsmm behind the engine's two row-major forms (see gemm.hpp). libxsmm is column-major:
// a row-major m×n matrix with row stride ld is its column-major n×m transpose with the same
// leading dimension, so row-major C = A·B is column-major Cᵀ = Bᵀ·Aᵀ with the operands
// swapped, and C = Aᵀ·B is Cᵀ = Bᵀ·A, the second operand transposed (TRANS_B).
#include "rl/nn/gemm.hpp"

#include <libxsmm.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>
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

// libxsmm's kernel for column-major C (M×N) = A·op(B), beta 0 or 1
template <typename S>
auto kernel(int M, int N, int K, int lda, int ldb, int ldc, bool beta1, bool trans_b) {
  const libxsmm_blasint m = M, n = N, k = K, la = lda, lb = ldb, lc = ldc;
  const S alpha = 1, beta = beta1 ? 1 : 0;
  const int flags = trans_b ? LIBXSMM_GEMM_FLAG_TRANS_B : LIBXSMM_GEMM_FLAG_NONE;
  const int prefetch = LIBXSMM_GEMM_PREFETCH_NONE;
  if constexpr (std::is_same_v<S, float>)
    return libxsmm_smmdispatch(m, n, k, &la, &lb, &lc, &alpha, &beta, &flags, &prefetch);
  else
    return libxsmm_dmmdispatch(m, n, k, &la, &lb, &lc, &alpha, &beta, &flags, &prefetch);
}

std::atomic<std::size_t> g_splits{0};
thread_local int t_threads = 1;

// row-major C (m×n) (+)= op(A)·B by blocks; trans_a: A is stored k×m
template <typename S>
void run_serial(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate,
                bool trans_a);

// the rows of C split over the team (outside a parallel region, for products worth it)
template <typename S>
void run(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate, bool trans_a) {
  const int team = t_threads;
  if (team <= 1 || omp_in_parallel() || m < 2 * team || double(m) * n * k < 1e6) {
    run_serial(m, n, k, A, lda, B, ldb, C, ldc, accumulate, trans_a);
    return;
  }
  ++g_splits;
#pragma omp parallel for schedule(static) num_threads(team)
  for (int t = 0; t < team; ++t) {
    const int r0 = int(long(m) * t / team), r1 = int(long(m) * (t + 1) / team);
    const S* a = trans_a ? A + r0 : A + std::size_t(r0) * lda;
    run_serial(r1 - r0, n, k, a, lda, B, ldb, C + std::size_t(r0) * ldc, ldc, accumulate, trans_a);
  }
}

template <typename S>
void run_serial(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate,
                bool trans_a) {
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
          auto fn = kernel<S>(nb, mb, kb, ldb, lda, ldc, beta1, trans_a);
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
      for (int p = 0; p < k; ++p) c = std::fma(A[std::size_t(i) * lda + p], B[std::size_t(p) * ldb + j], c);
      C[std::size_t(i) * ldc + j] = c;
    }
}
template <typename S>
void reference_tn(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate) {
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      S c = accumulate ? C[std::size_t(i) * ldc + j] : S(0);
      for (int p = 0; p < k; ++p) c = std::fma(A[std::size_t(p) * lda + i], B[std::size_t(p) * ldb + j], c);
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

// ---- bf16 ------------------------------------------------------------------------------

std::uint16_t to_bf16(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, 4);
  const std::uint32_t rounded = (u + 0x7fffu + ((u >> 16) & 1u)) >> 16;
  return std::uint16_t((u & 0x7fffffffu) > 0x7f800000u ? ((u >> 16) | 0x40u) : rounded);  // NaN stays quiet NaN
}
float from_bf16(std::uint16_t b) {
  const std::uint32_t u = std::uint32_t(b) << 16;
  float x;
  std::memcpy(&x, &u, 4);
  return x;
}
bool bf16_supported() { return libxsmm_get_target_archid() >= LIBXSMM_X86_AVX512_CPX; }

namespace {

// per-thread operand scratch: grows to the largest shape seen, then reused
struct Bf16Scratch {
  std::vector<std::uint16_t> a, b;
};
thread_local Bf16Scratch t_bf16;
std::uint16_t* grown(std::vector<std::uint16_t>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

// column-major C (M×N, ldc) (+)= A·B: A in VNNI pairs, element (i, p) at ((p/2)·M + i)·2 + p%2,
// B column-major K×N with ldb = K (K even, the padding zero)
void colmajor_bf16(int M, int N, int K, const std::uint16_t* A, const std::uint16_t* B, float* C, int ldc,
                   bool accumulate) {
  if (!bf16_supported())
    throw std::runtime_error("precision=bf16 needs a CPU with AVX512-BF16 (libxsmm target '" +
                             std::string(libxsmm_get_target_arch()) + "' has none); use precision=fp32");
  for (int n0 = 0; n0 < N; n0 += kBlock) {
    const int nb = std::min(kBlock, N - n0);
    for (int m0 = 0; m0 < M; m0 += kBlock) {
      const int mb = std::min(kBlock, M - m0);
      float* c = C + std::size_t(n0) * ldc + m0;
      for (int p0 = 0; p0 < K; p0 += kBlock) {  // kBlock is even: blocks stay on pair boundaries
        const int kb = std::min(kBlock, K - p0);
        const bool beta1 = accumulate || p0 > 0;
        const std::uint16_t* a = A + (std::size_t(p0 / 2) * M + m0) * 2;
        const std::uint16_t* b = B + std::size_t(n0) * K + p0;
        const libxsmm_blasint lm = mb, ln = nb, lk = kb, la = M, lb = K, lc = ldc;
        const float alpha = 1.f, beta = beta1 ? 1.f : 0.f;
        const int flags = LIBXSMM_GEMM_FLAG_VNNI_A, prefetch = LIBXSMM_GEMM_PREFETCH_NONE;
        if (auto fn = libxsmm_bsmmdispatch(lm, ln, lk, &la, &lb, &lc, &alpha, &beta, &flags, &prefetch)) {
          fn(reinterpret_cast<const libxsmm_bfloat16*>(a), reinterpret_cast<const libxsmm_bfloat16*>(b), c);
          continue;
        }
        ++g_fallbacks;
        for (int j = 0; j < nb; ++j)
          for (int i = 0; i < mb; ++i) {
            float acc = beta1 ? c[std::size_t(j) * ldc + i] : 0.f;
            for (int p = 0; p < kb; ++p)
              acc = std::fmaf(from_bf16(a[(std::size_t(p / 2) * M + i) * 2 + p % 2]), from_bf16(b[std::size_t(j) * K + p]),
                              acc);
            c[std::size_t(j) * ldc + i] = acc;
          }
      }
    }
  }
}

// VNNI pack of the K×M matrix src (row-major, element (p, i) at src[p·ld + i]; transposed:
// at src[i·ld + p]) into out, rows padded to an even count
void pack_vnni(int K, int M, const float* src, int ld, bool transposed, std::uint16_t* out) {
  const int Kp = (K + 1) & ~1;
  for (int p = 0; p < Kp; p += 2) {
    std::uint16_t* o = out + std::size_t(p / 2) * M * 2;
    if (!transposed) {
      const float* r0 = src + std::size_t(p) * ld;
      const float* r1 = p + 1 < K ? src + std::size_t(p + 1) * ld : nullptr;
      for (int i = 0; i < M; ++i) {
        o[2 * i] = to_bf16(r0[i]);
        o[2 * i + 1] = r1 ? to_bf16(r1[i]) : 0;
      }
    } else {
      for (int i = 0; i < M; ++i) {
        o[2 * i] = to_bf16(src[std::size_t(i) * ld + p]);
        o[2 * i + 1] = p + 1 < K ? to_bf16(src[std::size_t(i) * ld + p + 1]) : 0;
      }
    }
  }
}
// column-major K×N operand with ldb = Kp: column j holds element (p, j) = src[j·ld + p]
// (rows of a row-major N×K matrix), or src[p·ld + j] when transposed (columns of K×N)
void pack_cols(int K, int N, const float* src, int ld, bool transposed, std::uint16_t* out) {
  const int Kp = (K + 1) & ~1;
  for (int j = 0; j < N; ++j) {
    std::uint16_t* o = out + std::size_t(j) * Kp;
    if (!transposed)
      for (int p = 0; p < K; ++p) o[p] = to_bf16(src[std::size_t(j) * ld + p]);
    else
      for (int p = 0; p < K; ++p) o[p] = to_bf16(src[std::size_t(p) * ld + j]);
    if (Kp > K) o[K] = 0;
  }
}

}  // namespace

// row-major C = A·B is column-major Cᵀ (n×m) = Bᵀ·Aᵀ: the VNNI operand is Bᵀ (n×k), the plain
// one Aᵀ (k×m), whose columns are A's rows
void nn_bf16(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate,
             bool b_transposed) {
  if (m <= 0 || n <= 0) return;
  const int kp = (k + 1) & ~1;
  std::uint16_t* a = grown(t_bf16.a, std::size_t(kp) * n);
  std::uint16_t* b = grown(t_bf16.b, std::size_t(kp) * m);
  pack_vnni(k, n, B, ldb, b_transposed, a);
  pack_cols(k, m, A, lda, false, b);
  colmajor_bf16(n, m, kp, a, b, C, ldc, accumulate);
}
// row-major C = Aᵀ·B (A stored k×m) is column-major Cᵀ (n×m) = Bᵀ·A: the VNNI operand is Bᵀ,
// the plain one A (k×m column-major: A's columns)
void tn_bf16(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate) {
  if (m <= 0 || n <= 0) return;
  const int kp = (k + 1) & ~1;
  std::uint16_t* a = grown(t_bf16.a, std::size_t(kp) * n);
  std::uint16_t* b = grown(t_bf16.b, std::size_t(kp) * m);
  pack_vnni(k, n, B, ldb, false, a);
  pack_cols(k, m, A, lda, true, b);
  colmajor_bf16(n, m, kp, a, b, C, ldc, accumulate);
}

void set_threads(int n) { t_threads = n < 1 ? 1 : n; }
int threads() { return t_threads; }

std::size_t fallbacks() { return g_fallbacks.load(); }
std::size_t splits() { return g_splits.load(); }
const char* target_arch() { return libxsmm_get_target_arch(); }

}  // namespace fdpi::rl::nn::gemm
