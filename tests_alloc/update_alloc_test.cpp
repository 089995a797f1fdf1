// An update performs no heap allocation after the first: a counting global allocator
// around the third update of every algorithm, at the paper's shapes (batch 256, 2×256).
// (A separate binary: replacing operator new affects everything linked with it.)
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <Eigen/Core>
#include <atomic>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "rl/algo/registry.hpp"
#include "rl/nn/gemm.hpp"
#include "rl/nn/mlp.hpp"
#include "sim/core/rng.hpp"

// the replacements pair malloc with free; GCC cannot see that they replace the builtins
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> g_allocs{0};

// Eigen's heap storage comes from malloc, not operator new: count malloc / calloc / realloc
// too (glibc lets a program interpose them; the real ones are __libc_*)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  ++g_allocs;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t k) {
  ++g_allocs;
  return __libc_calloc(n, k);
}
void* realloc(void* p, std::size_t n) {
  ++g_allocs;
  return __libc_realloc(p, n);
}
}
void* operator new(std::size_t n) {
  if (void* p = std::malloc(n ? n : 1)) return p;  // counted in malloc
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("no allocation in an update after the first, for every algorithm") {
  Eigen::setNbThreads(1);
  for (const auto& info : fdpi::rl::algorithms()) {
    if (fdpi::rl::is_on_policy(info.id) || fdpi::rl::is_fcsrl(info.id)) continue;  // their own cases below
    CAPTURE(info.id);
    for (const char* prec : {"fp32", "bf16"}) {
    if (std::string(prec) == "bf16" && !fdpi::rl::nn::gemm::bf16_supported()) continue;
    CAPTURE(prec);
    fdpi::rl::Settings s = fdpi::rl::algo_settings(info.id);
    s.set(std::string("precision=") + prec, info.id);
    auto a = fdpi::rl::make_algorithm(info.id, 60, 2, s, 1);
    fdpi::rl::ReplayBuffer buf(1024, 60, 2, 3);
    fdpi::sim::Rng r(4);
    std::vector<float> x(60), u(2), x2(60);
    for (int k = 0; k < 1024; ++k) {
      for (auto& v : x) v = float(r.uniform(-1, 1));
      for (auto& v : x2) v = float(r.uniform(-1, 1));
      for (auto& v : u) v = float(r.uniform(-1, 1));
      buf.add(x.data(), u.data(), x2.data(), float(r.uniform()), r.uniform() < 0.3, false, 0.1f, -0.1f, k % 2);
    }
    fdpi::rl::Batch<float> b;
    fdpi::rl::Metrics m;
    for (int k = 0; k < 2; ++k) {
      buf.sample(256, b);
      a->update(b, m);
    }
    buf.sample(256, b);
    const long before = g_allocs.load();
    a->update(b, m);
    const long n = g_allocs.load() - before;
    CHECK(n == 0);
    }
  }
}

TEST_CASE("an MLP's forward and backward passes at one batch size allocate nothing (fp32 and bf16)") {
  for (auto prec : {fdpi::rl::nn::Precision::FP32, fdpi::rl::nn::Precision::BF16}) {
    if (prec == fdpi::rl::nn::Precision::BF16 && !fdpi::rl::nn::gemm::bf16_supported()) continue;
    fdpi::sim::Rng rng(1);
    fdpi::rl::nn::Mlp<float> net({60, 256, 256, 2});
    net.init_truncated_normal(rng);
    net.set_precision(prec);
    fdpi::rl::nn::Mat<float> X = fdpi::rl::nn::Mat<float>::Random(256, 60), G = fdpi::rl::nn::Mat<float>::Random(256, 2), dX;
    net.forward(X);
    net.backward(G, &dX);  // the first pass sizes the workspaces
    const long before = g_allocs.load();
    for (int i = 0; i < 3; ++i) {
      net.forward(X);
      net.zero_grad();
      net.backward(G, &dX);
    }
    CHECK(g_allocs.load() - before == 0);
    CHECK(std::isfinite(dX.sum()));
  }
  // the counter is live: an allocation is counted
  const long before = g_allocs.load();
  auto* p = new std::vector<int>(17);
  CHECK(g_allocs.load() - before >= 1);
  delete p;
}

TEST_CASE("on-policy updates: allocations after the first (the paper's 4000-step epoch)") {
  Eigen::setNbThreads(1);
  for (const auto& info : fdpi::rl::algorithms()) {
    if (!fdpi::rl::is_on_policy(info.id)) continue;
    CAPTURE(info.id);
    fdpi::rl::Settings s = fdpi::rl::algo_settings(info.id);
    auto a = fdpi::rl::make_on_policy_algorithm(info.id, 60, 2, s, 1);
    fdpi::rl::RolloutBuffer buf(4000, 60, 2, 0.99, 0.95, 0.95);
    fdpi::sim::Rng r(4);
    std::vector<float> x(60), u(2);
    fdpi::rl::RolloutBatch<float> b;
    fdpi::rl::Metrics m;
    auto fill = [&] {
      for (int k = 0; k < 4000; ++k) {
        for (auto& v : x) v = float(r.uniform(-1, 1));
        for (auto& v : u) v = float(r.uniform(-1, 1));
        buf.store(x.data(), u.data(), r.uniform(), r.uniform() < 0.3, r.uniform(), r.uniform(), -2.0);
        if (k % 1000 == 999) buf.finish_path(0, 0);
      }
      buf.get(b);
    };
    for (int k = 0; k < 2; ++k) {
      fill();
      a->update(b, 1.0, m);
    }
    fill();
    const long before = g_allocs.load();
    a->update(b, 1.0, m);
    const long n = g_allocs.load() - before;
    CHECK(n == 0);
  }
}

TEST_CASE("FCSRL: no allocation in an update after the first (batch 256, window 10, 2×256)") {
  Eigen::setNbThreads(1);
  fdpi::rl::Settings s = fdpi::rl::algo_settings("fcsrl");
  fdpi::rl::Fcsrl<float> a(60, 2, s, 1);
  fdpi::rl::EpisodeReplay buf(4096, 60, 2, 1, 300, 3);
  fdpi::sim::Rng r(4);
  std::vector<float> x(60), u(2), x2(60);
  for (int k = 0; k < 4000; ++k) {
    for (auto& v : x) v = float(r.uniform(-1, 1));
    for (auto& v : x2) v = float(r.uniform(-1, 1));
    for (auto& v : u) v = float(r.uniform(-1, 1));
    const bool end = k % 250 == 249;
    buf.add(0, x.data(), u.data(), x2.data(), float(r.uniform()), r.uniform() < 0.3 ? 1.f : 0.f, r.uniform() < 0.01,
            end);
    if (end) buf.commit(0);
  }
  fdpi::rl::SeqBatch<float> b;
  fdpi::rl::Metrics m;
  fdpi::rl::nn::Mat<float> X(8, 60), eps(8, 2), U;
  X.setConstant(0.1f);
  eps.setZero();
  for (int k = 0; k < 3; ++k) {  // updates 0 and 2 include the actor step
    buf.sample(256, a.window(), b);
    a.update(b, m);
    a.act(X, eps, true, U);
  }
  for (int k = 0; k < 2; ++k) {  // one update with and one without the actor step
    buf.sample(256, a.window(), b);
    const long before = g_allocs.load();
    a.update(b, m);
    a.act(X, eps, true, U);
    CHECK(g_allocs.load() - before == 0);
  }
}
