// Replay buffer: ring overwrite, the violation share, sampling only what is stored.
#include <doctest/doctest.h>

#include <set>

#include "rl/buffer/replay.hpp"

using namespace fdpi::rl;

TEST_CASE("ring buffer keeps the last `capacity` transitions and their violation share") {
  ReplayBuffer buf(3, 1, 1, 7);
  const float costs[5] = {1, 0, 1, 1, 0};
  for (int k = 0; k < 5; ++k) {
    const float x = float(k), u = -float(k), x2 = float(k) + 0.5f;
    buf.add(&x, &u, &x2, 10.f * k, costs[k], k == 4, 0.1f * k, -0.1f * k, k % 2 == 1);
  }
  CHECK(buf.size() == 3);
  CHECK(buf.violation_share() == doctest::Approx(2.0 / 3.0));  // costs of k = 2, 3, 4
  Batch<float> b;
  buf.sample(64, b);
  std::set<int> seen;
  for (int i = 0; i < b.size(); ++i) {
    const int k = int(b.x(i, 0));
    seen.insert(k);
    CHECK(k >= 2);  // k = 0, 1 were overwritten
    CHECK(b.u(i, 0) == -float(k));
    CHECK(b.x2(i, 0) == float(k) + 0.5f);
    CHECK(b.r(i) == 10.f * k);
    CHECK(b.c(i) == costs[k]);
    CHECK(b.d(i) == (k == 4 ? 1.f : 0.f));
    CHECK(b.lp(i) == doctest::Approx(0.1 * k));
    CHECK(b.ld(i) == doctest::Approx(-0.1 * k));
    CHECK(b.dual(i) == (k % 2 == 1 ? 1.f : 0.f));
  }
  CHECK(seen.size() == 3);  // uniform sampling reaches every stored transition
}
