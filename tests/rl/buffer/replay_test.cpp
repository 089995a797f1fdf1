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

TEST_CASE("sample_recent draws from the newest records only, across the ring's wrap") {
  ReplayBuffer buf(5, 1, 1, 3);
  for (int k = 0; k < 7; ++k) {  // 7 writes into 5 slots: k = 2..6 stored, the newest k = 6 in slot 1
    const float x = float(k), u = 0, x2 = 0;
    buf.add(&x, &u, &x2, 0, k >= 5 ? 1.f : 0.f, false, 0, 0);
  }
  Batch<float> b;
  buf.sample_recent(64, 3, b);
  std::set<int> seen;
  for (int i = 0; i < b.size(); ++i) seen.insert(int(b.x(i, 0)));
  CHECK(seen == std::set<int>{4, 5, 6});
  buf.sample_recent(64, 100, b);  // more than stored: all of it
  seen.clear();
  for (int i = 0; i < b.size(); ++i) seen.insert(int(b.x(i, 0)));
  CHECK(seen == std::set<int>{2, 3, 4, 5, 6});
  CHECK(b.c(0) == (b.x(0, 0) >= 5 ? 1.f : 0.f));
  buf.sample_old(64, 2, b);  // all but the 2 newest: k = 2, 3, 4 (slots 2, 3, 4)
  seen.clear();
  for (int i = 0; i < b.size(); ++i) seen.insert(int(b.x(i, 0)));
  CHECK(seen == std::set<int>{2, 3, 4});
  buf.sample_old(64, 4, b);  // only the oldest is left
  seen.clear();
  for (int i = 0; i < b.size(); ++i) seen.insert(int(b.x(i, 0)));
  CHECK(seen == std::set<int>{2});
  buf.sample_old(64, 5, b);  // nothing left
  CHECK(b.size() == 0);
}

TEST_CASE("sample_old before the ring is full: from the first record on") {
  ReplayBuffer buf(8, 1, 1, 5);
  for (int k = 0; k < 5; ++k) {
    const float x = float(k), u = 0, x2 = 0;
    buf.add(&x, &u, &x2, 0, 0, false, 0, 0);
  }
  Batch<float> b;
  buf.sample_old(64, 2, b);
  std::set<int> seen;
  for (int i = 0; i < b.size(); ++i) seen.insert(int(b.x(i, 0)));
  CHECK(seen == std::set<int>{0, 1, 2});
}

#include "rl/buffer/episode_replay.hpp"

TEST_CASE("episode replay: episodes enter whole when they end; windows run on in order and wrap") {
  using fdpi::rl::EpisodeReplay;
  using fdpi::rl::SeqBatch;
  // 2 envs, capacity 7; each transition's x = its id, x2 = id + 0.5
  EpisodeReplay rb(7, 1, 1, 2, 4, 3);
  auto add = [&](int env, float id, bool term, bool trunc, float c = 0) {
    const float x = id, x2 = id + 0.5f, u = -id;
    rb.add(env, &x, &u, &x2, id * 10, c, term, trunc);
  };
  add(0, 1, false, false);
  add(1, 11, false, false, 1);
  add(0, 2, false, false);
  CHECK(rb.size() == 0);  // nothing finished yet
  CHECK(rb.pending(0) == 2);
  add(1, 12, true, false);
  rb.commit(1);  // env 1's episode first: ids 11, 12
  CHECK(rb.size() == 2);
  add(0, 3, false, true);
  rb.commit(0);  // then 1, 2, 3
  CHECK(rb.size() == 5);
  CHECK(rb.violation_share() == doctest::Approx(1.0 / 5));
  SeqBatch<double> b;
  for (int rep = 0; rep < 20; ++rep) {
    rb.sample(4, 3, b);
    for (int k = 0; k < 4; ++k) {
      // ring order 11 12 1 2 3: entry n of a window is n places on, mod 5
      const double order[5] = {11, 12, 1, 2, 3};
      int start = -1;
      for (int j = 0; j < 5; ++j)
        if (order[j] == b.x(k, 0)) start = j;
      REQUIRE(start >= 0);
      for (int n = 0; n < 3; ++n) {
        const double id = order[(start + n) % 5];
        const Eigen::Index row = b.row(n, k);
        CHECK(b.x2(row, 0) == id + 0.5);
        CHECK(b.u(row, 0) == -id);
        CHECK(b.r(row) == doctest::Approx(id * 10));
        CHECK(b.term(row) == (id == 12 ? 1.0 : 0.0));
        CHECK(b.trunc(row) == (id == 3 ? 1.0 : 0.0));
      }
    }
  }
  // a 3-transition episode fills the ring (capacity 7: 11 12 1 2 3 4 5) and its last entry
  // wraps onto the oldest, 11
  add(1, 4, false, false);
  add(1, 5, false, false);
  add(1, 6, false, true);
  rb.commit(1);
  CHECK(rb.size() == 7);
  CHECK(rb.violation_share() == 0.0);  // the costly transition 11 was overwritten
}
