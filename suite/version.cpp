#include "rl/nn/gemm.hpp"
#include "suite/version.hpp"

#include "fdpi_commit.hpp"

namespace fdpi::suite {

const char* version() { return FDPI_VERSION; }
const char* commit() { return FDPI_COMMIT; }

std::string numeric_platform() {
  std::string s;
#if defined(__clang__)
  s = "clang-" + std::to_string(__clang_major__) + "." + std::to_string(__clang_minor__) + "." +
      std::to_string(__clang_patchlevel__);
#elif defined(__GNUC__)
  s = "gcc-" + std::to_string(__GNUC__) + "." + std::to_string(__GNUC_MINOR__) + "." + std::to_string(__GNUC_PATCHLEVEL__);
#else
  s = "unknown-compiler";
#endif
#if defined(__x86_64__)
  s += " x86_64";
#elif defined(__aarch64__)
  s += " aarch64";
#else
  s += " other-arch";
#endif
  // the extensions Eigen and the compiler's own vectoriser choose code paths by
  const char* const ext[] = {
#ifdef __SSE4_2__
      "sse4.2",
#endif
#ifdef __AVX__
      "avx",
#endif
#ifdef __AVX2__
      "avx2",
#endif
#ifdef __FMA__
      "fma",
#endif
#ifdef __F16C__
      "f16c",
#endif
#ifdef __AVX512F__
      "avx512f",
#endif
#ifdef __AVX512DQ__
      "avx512dq",
#endif
#ifdef __AVX512BW__
      "avx512bw",
#endif
#ifdef __AVX512VL__
      "avx512vl",
#endif
#ifdef __AVX512BF16__
      "avx512bf16",
#endif
#ifdef __AVX512FP16__
      "avx512fp16",
#endif
#ifdef __ARM_NEON
      "neon",
#endif
      nullptr};
  for (const char* const* e = ext; *e; ++e) s += std::string(" ") + *e;
  // and the networks' GEMM kernels: libxsmm generates them at run time for the CPU it finds
  s += std::string(" gemm:libxsmm-") + rl::nn::gemm::target_arch();
  return s;
}

}  // namespace fdpi::suite
