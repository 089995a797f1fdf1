// The GEMM engine of the networks: row-major products on libxsmm's JIT kernels (Debian's
// libxsmm 1.17, linked statically), with one rule for the arithmetic that a test can check:
// every element of C is one chain of fused multiply-adds over k = 0…K−1, in order,
//     c ← fma(a_ik, b_kj, c),
// starting from 0 (assign) or from C's value (accumulate). That is what libxsmm's kernels do
// on every shape we use (tests/rl/nn/gemm_test.cpp checks it bit for bit against the plain
// loop), so the bits depend neither on the blocking below nor on the thread count.
//
// Two forms cover the networks:
//   nn:  C[m×n] (+)= A[m×k] · B[k×n]       forward z = x·W, dX = δ·Wᵀ (with Wᵀ stored), jvp
//   tn:  C[m×n] (+)= A[k×m]ᵀ · B[k×n]      dW += xᵀ·δ
// libxsmm has no kernel with the transposed operand in the first position, so dX reads a
// transposed copy of W (transpose()), made by the network right before its backward pass.
//
// Shapes are cut into blocks of at most kBlock along every dimension (blocks along k
// continue the chain through C, so the result is the same as one long chain); a shape for
// which no kernel can be generated falls back to the reference loop (counted in fallbacks()).
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace fdpi::rl::nn::gemm {

inline constexpr int kBlock = 256;

// C = A·B (accumulate: C += A·B); lda, ldb, ldc are row strides (elements)
void nn(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate);
void nn(int m, int n, int k, const double* A, int lda, const double* B, int ldb, double* C, int ldc, bool accumulate);
// C = Aᵀ·B (accumulate: C += Aᵀ·B); A is stored k×m
void tn(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate);
void tn(int m, int n, int k, const double* A, int lda, const double* B, int ldb, double* C, int ldc, bool accumulate);
// out[n×m] = in[m×n]ᵀ
void transpose(int m, int n, const float* in, int ldi, float* out, int ldo);
void transpose(int m, int n, const double* in, int ldi, double* out, int ldo);

// the reference the kernels are held to (one fma chain per element, k in order)
template <typename S>
void reference_nn(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate);
template <typename S>
void reference_tn(int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc, bool accumulate);

// ---- bf16 (opt-in: `precision=bf16`) --------------------------------------------------
// The same two forms with both operands rounded to bf16 (round to nearest even) and the
// products accumulated in fp32 by libxsmm's AVX512-BF16 kernels (VNNI pairs along k; the
// rounding of the accumulation is the kernel's own, not one fma chain). nn_bf16 can read B
// transposed (b_transposed: B stored n×k, the product A·Bᵀ), which is how dX = δ·Wᵀ is
// computed without a transposed copy. Operands are converted into per-thread scratch that
// grows to the largest shape seen and is then reused (no allocation in steady state).
void nn_bf16(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate,
             bool b_transposed = false);
void tn_bf16(int m, int n, int k, const float* A, int lda, const float* B, int ldb, float* C, int ldc, bool accumulate);
// fp32 → bf16 bits, round to nearest even (NaN stays NaN), and back
std::uint16_t to_bf16(float x);
float from_bf16(std::uint16_t b);
// true where this CPU has bf16 kernels (AVX512-BF16); without them nn_bf16/tn_bf16 throw
bool bf16_supported();

// Threads for a product called outside an OpenMP parallel region (a network that runs
// alone, e.g. the policy between the critics' parallel sections): its output rows are split
// over the team. Each element is still one chain over k, so the bits do not depend on the
// team size. Per calling thread; ThreadsScope sets it for the duration of an update.
void set_threads(int n);
int threads();
struct ThreadsScope {
  int saved;
  explicit ThreadsScope(int n) : saved(threads()) { set_threads(n); }
  ~ThreadsScope() { set_threads(saved); }
  ThreadsScope(const ThreadsScope&) = delete;
  ThreadsScope& operator=(const ThreadsScope&) = delete;
};

// blocks computed by the reference loop because libxsmm returned no kernel (0 on every
// machine we know; the benchmarks print it)
std::size_t fallbacks();
// products whose rows were split over a team (ThreadsScope)
std::size_t splits();
// the instruction set libxsmm's JIT generates for on this machine ("cpx", "skx", "hsw", ...)
const char* target_arch();

}  // namespace fdpi::rl::nn::gemm
