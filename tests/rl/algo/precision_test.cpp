// precision=bf16 (GEMM inputs rounded to bf16, fp32 accumulation) against fp32: one SAC-FDPI
// update at the paper's shapes gives the same losses within a stated tolerance; bf16 is
// deterministic; the setting is refused where it cannot run.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "rl/algo/registry.hpp"
#include "rl/algo/sac_fdpi.hpp"
#include "rl/nn/gemm.hpp"
#include "sim/core/rng.hpp"

using namespace fdpi::rl;

namespace {
constexpr int kObs = 60, kAct = 2, kB = 256;

Batch<float> batch(uint64_t seed) {
  fdpi::sim::Rng r(seed);
  Batch<float> b;
  b.resize(kB, kObs, kAct);
  for (int i = 0; i < kB; ++i) {
    for (int j = 0; j < kObs; ++j) b.x(i, j) = float(r.uniform(-1, 1)), b.x2(i, j) = float(r.uniform(-1, 1));
    for (int j = 0; j < kAct; ++j) b.u(i, j) = float(r.uniform(-0.9, 0.9));
    b.r(i) = float(r.uniform(-1, 1));
    b.c(i) = r.uniform() < 0.1 ? 1.f : 0.f;
    b.d(i) = 0;
    b.lp(i) = float(r.uniform(-0.5, 0.5));
    b.ld(i) = float(r.uniform(-0.5, 0.5));
    b.dual(i) = float(i % 2);
  }
  return b;
}

double get(const Metrics& m, const char* key) {
  for (int i = 0; i < m.n; ++i)
    if (std::strcmp(m.names[i], key) == 0) return m.values[i];
  FAIL("no metric " << key);
  return 0;
}

Metrics updates(const std::string& precision, int n) {
  Settings s = sac_fdpi_settings();
  s.set("precision=" + precision, "test");
  SacFdpi<float> a(kObs, kAct, s, 7, false);
  Metrics m;
  for (int k = 0; k < n; ++k) a.update(batch(100 + k), m);
  return m;
}
}  // namespace

TEST_CASE("precision: bf16 losses of SAC-FDPI updates within 0.5 % (+5e-4) of fp32's; bf16 deterministic") {
  if (!fdpi::rl::nn::gemm::bf16_supported()) {
    MESSAGE("no AVX512-BF16 on this CPU: precision=bf16 is refused (tested below)");
    return;
  }
  const Metrics f = updates("fp32", 3), h = updates("bf16", 3), h2 = updates("bf16", 3);
  int compared = 0;
  double worst = 0;
  for (const char* key : {"Loss/Q", "Loss/G", "Loss/Gr", "Loss/pi", "Value/G", "Loss/Gd", "Loss/pi_dual"}) {
    CAPTURE(key);
    const double a = get(f, key), b = get(h, key);
    REQUIRE(std::isfinite(b));
    // bf16 keeps 8 significant bits (2^-8 relative per operand). Measured after three
    // updates: 0.002-0.07 % on the critic and policy losses, 0.9 % on the dual policy loss
    // (0.0236 vs 0.0239: a difference of cancelling terms, so judged absolutely as well)
    CHECK(std::abs(a - b) <= 0.005 * std::abs(a) + 5e-4);
    CHECK(a != b);  // bf16 did change the arithmetic
    worst = std::max(worst, std::abs(a - b) / std::abs(a));
    CHECK(get(h2, key) == b);
    ++compared;
  }
  CHECK(compared == 7);
  MESSAGE("largest relative difference of a loss, bf16 against fp32: " << worst);
}

TEST_CASE("precision: a name the setting does not know is refused, listing the accepted ones") {
  Settings s = sac_fdpi_settings();
  CHECK_THROWS_WITH_AS(s.set("precision=fp16", "sac-fdpi"), doctest::Contains("one of fp32 (0), bf16 (1)"),
                       UnknownSetting);
  s.set("precision=bf16", "sac-fdpi");
  CHECK(s["precision"] == 1);
  if (!fdpi::rl::nn::gemm::bf16_supported())
    CHECK_THROWS_WITH(SacFdpi<float>(kObs, kAct, s, 1, false), doctest::Contains("AVX512-BF16"));
}
