// FCSRL (spec algorithms §17): the two-hot symlog head, the PID multiplier, the window
// targets (TD(1) returns, max-cost feasibility scores, masks) against hand-computed values,
// the representation losses by hand and recomputed from the networks, every gradient
// against finite differences, and determinism.
#include <doctest/doctest.h>

#include "tests/rl/grad_check.hpp"

#include <cmath>
#include <functional>

#include "rl/algo/fcsrl.hpp"

using namespace fdpi::rl;
using fdpi::test::check_grad;
using fdpi::sim::Rng;
using M = nn::Mat<double>;

namespace {
constexpr int kObs = 3, kAct = 2, kB = 5;

Settings small(int nstep = 3, int unroll = 2) {
  Settings s = fcsrl_settings();
  s.set("hidden=8", "test");
  s.set("z_dim=4", "test");
  s.set("buckets=7", "test");
  s.set("nstep=" + std::to_string(nstep), "test");
  s.set("unroll=" + std::to_string(unroll), "test");
  s.set("gamma=0.5", "test");
  return s;
}

// windows of N entries with hand-set end flags per window b: "...": none, "t": terminate, "r":
// truncate at the given entry
SeqBatch<double> windows(int N, const std::vector<std::string>& ends, uint64_t seed) {
  Rng r(seed);
  SeqBatch<double> b;
  b.resize(kB, N, kObs, kAct);
  for (Eigen::Index i = 0; i < b.x.size(); ++i) b.x.data()[i] = r.uniform(-1, 1);
  for (Eigen::Index i = 0; i < b.x2.size(); ++i) b.x2.data()[i] = r.uniform(-1, 1);
  for (Eigen::Index i = 0; i < b.u.size(); ++i) b.u.data()[i] = r.uniform(-0.9, 0.9);
  for (int i = 0; i < kB; ++i)
    for (int n = 0; n < N; ++n) {
      const Eigen::Index row = b.row(n, i);
      b.r(row) = r.uniform(-1, 1);
      b.c(row) = r.uniform() < 0.4 ? double(1 + r.below(3)) : 0.0;
      const char e = ends[size_t(i)][size_t(n)];
      b.term(row) = e == 't';
      b.trunc(row) = e == 'r';
    }
  return b;
}

}  // namespace

TEST_CASE("two-hot symlog encoding: round trip inside the range, the code's cancelling edges outside") {
  const TwoHot t(63, -2.0, 4.0);
  CHECK(t.bucket(0) == -2.0);
  CHECK(t.bucket(62) == doctest::Approx(4.0).epsilon(1e-15));
  CHECK(symlog(std::exp(2.0) - 1) == doctest::Approx(2.0));
  CHECK(symexp(symlog(-3.7)) == doctest::Approx(-3.7));
  for (double y : {0.0, 0.3, 1.0, 2.5, 4.0, 10.0, 40.0, -0.5, -3.0}) {
    int kb, ka;
    double wb, wa;
    t.encode(y, kb, wb, ka, wa);
    CHECK(wb >= -1e-12);
    CHECK(wa >= -1e-12);
    CHECK(wb + wa == doctest::Approx(1.0));
    CHECK(ka - kb <= 1);
    // Σ w_k b_k = symlog(y), so symexp of the expected bucket gives y back
    CHECK(symexp(wb * t.bucket(kb) + wa * t.bucket(ka)) == doctest::Approx(y).epsilon(1e-9));
  }
  {  // exactly on bucket 31 (symlog value 1.0): all weight below
    int kb, ka;
    double wb, wa;
    t.encode(symexp(t.bucket(31)), kb, wb, ka, wa);
    CHECK(kb == 31);
    CHECK(wb == doctest::Approx(1.0));
    CHECK(wa == doctest::Approx(0.0).scale(1));
  }
  for (double y : {symexp(4.5), symexp(-2.5)}) {  // beyond the buckets: one edge, weights cancel
    int kb, ka;
    double wb, wa;
    t.encode(y, kb, wb, ka, wa);
    CHECK(kb == ka);
    CHECK(wb + wa == doctest::Approx(0.0).scale(1));
  }
  // decoding: a dominant logit decodes to its bucket, equal logits to the mean bucket (1.0)
  Eigen::RowVectorXd logits = Eigen::RowVectorXd::Zero(63);
  CHECK(t.mean(logits) == doctest::Approx(symexp(1.0)));
  logits(10) = 60;
  CHECK(t.mean(logits) == doctest::Approx(symexp(t.bucket(10))).epsilon(1e-9));
}

TEST_CASE("PID multiplier: hand-computed steps, the integral floor and the cap") {
  PidLagrangian p(0.02, 0.005, 0.01, 0.75, 0.0);
  p.update(30, 10);  // e = 20, I = 20, D = 20: 0.4 + 0.1 + 0.2
  CHECK(p.lambda == doctest::Approx(0.7));
  p.update(5, 10);  // e = −5, I = 15, D = max(0, −25) = 0: −0.1 + 0.075 → clipped to 0
  CHECK(p.lambda == 0.0);
  p.update(25, 10);  // e = 15, I = 30, D = 20: 0.3 + 0.15 + 0.2 = 0.65
  CHECK(p.lambda == doctest::Approx(0.65));
  p.update(60, 10);  // e = 50: 1.0 + 0.4 + 0.35 → capped
  CHECK(p.lambda == 0.75);
  for (int k = 0; k < 100; ++k) p.update(0, 10);  // the integral stops at −0.3/K_I = −60
  CHECK(p.integral == doctest::Approx(-60.0));
}

TEST_CASE("window targets: TD(1) returns to the first end, max-cost scores, masks (hand-computed)") {
  // N = 3 (nstep 3, unroll 2), γ = 0.5; windows: no end, terminate at 0, truncate at 1,
  // terminate at 1, truncate at 2 (the last entry: ignored by the feasibility chain)
  const std::vector<std::string> ends = {"...", "t..", ".r.", ".t.", "..r"};
  Fcsrl<double> a(kObs, kAct, small(), 3);
  const SeqBatch<double> b = windows(3, ends, 4);
  a.targets(b);
  const auto& vr = a.bootstrap_reward();
  const auto& vc = a.bootstrap_cost();
  const auto& fb = a.feasibility_bootstrap();
  auto R = [&](int n, int i) { return b.r(b.row(n, i)); };
  auto C = [&](int n, int i) { return b.c(b.row(n, i)); };
  // rewards: y = Σ_{n≤e} γⁿ r_n + γ^{e+1}(1 − term_e) v
  const double yr[kB] = {R(0, 0) + 0.5 * R(1, 0) + 0.25 * R(2, 0) + 0.125 * vr(0, 0), R(0, 1),
                         R(0, 2) + 0.5 * R(1, 2) + 0.25 * vr(2, 0), R(0, 3) + 0.5 * R(1, 3),
                         R(0, 4) + 0.5 * R(1, 4) + 0.25 * R(2, 4) + 0.125 * vr(4, 0)};
  const double yc[kB] = {C(0, 0) + 0.5 * C(1, 0) + 0.25 * C(2, 0) + 0.125 * vc(0, 0), C(0, 1),
                         C(0, 2) + 0.5 * C(1, 2) + 0.25 * vc(2, 0), C(0, 3) + 0.5 * C(1, 3),
                         C(0, 4) + 0.5 * C(1, 4) + 0.25 * C(2, 4) + 0.125 * vc(4, 0)};
  for (int i = 0; i < kB; ++i) {
    CHECK(a.reward_target()(i) == doctest::Approx(yr[i]).epsilon(1e-12));
    CHECK(a.cost_target()(i) == doctest::Approx(yc[i]).epsilon(1e-12));
  }
  // bootstrap rows: the first end (or the last entry) for the returns; for the
  // feasibility chain the entry after a truncation, the window end otherwise
  const Eigen::Index qrow[kB] = {b.row(2, 0), b.row(0, 1), b.row(1, 2), b.row(1, 3), b.row(2, 4)};
  const Eigen::Index frow[kB] = {b.row(2, 0), b.row(1, 1), b.row(2, 2), b.row(2, 3), b.row(2, 4)};
  for (int i = 0; i < kB; ++i) {
    CHECK(a.reward_bootstrap_rows()[size_t(i)] == qrow[i]);
    CHECK(a.feasibility_bootstrap_rows()[size_t(i)] == frow[i]);
  }
  // the terminated windows bootstrap nothing into the feasibility chain
  CHECK(fb(1) == 0.0);
  CHECK(fb(3) == 0.0);
  // f̄ = symexp(Σ softmax(head(z̄_s(x'))) b) at the bootstrap row
  {
    M x = b.x2.row(frow[0]);
    const M z = a.fixed_encoder().zs(x);
    const M logits = a.head().net.forward(z, 5);
    CHECK(fb(0) == doctest::Approx(a.twohot().mean(logits.row(0))).epsilon(1e-12));
  }
  // scores y_h = max(c_h, 0.9 y_{h+1}); y_{N−1} = f̄ (window 0)
  const auto& fy = a.feasibility_target();
  const auto& mask = a.mask();
  auto Y = [&](int h, int i) { return fy(Eigen::Index(h) * kB + i); };
  auto Mk = [&](int h, int i) { return mask(Eigen::Index(h) * kB + i); };
  const double y1_0 = std::max(C(1, 0), 0.9 * fb(0));
  CHECK(Y(1, 0) == doctest::Approx(y1_0));
  CHECK(Y(0, 0) == doctest::Approx(std::max(C(0, 0), 0.9 * y1_0)));
  CHECK(Y(0, 1) == doctest::Approx(C(0, 1)));  // terminated at 0: max(c_0, 0)
  const double y1_2 = std::max(C(1, 2), 0.9 * fb(2));  // truncated at 1: f̄ of the next entry
  CHECK(Y(1, 2) == doctest::Approx(y1_2));
  CHECK(Y(0, 2) == doctest::Approx(std::max(C(0, 2), 0.9 * y1_2)));
  CHECK(Y(1, 3) == doctest::Approx(C(1, 3)));
  CHECK(Y(0, 3) == doctest::Approx(std::max(C(0, 3), 0.9 * C(1, 3))));
  const double y1_4 = std::max(C(1, 4), 0.9 * fb(4));  // the truncation at the last entry is not seen
  CHECK(Y(0, 4) == doctest::Approx(std::max(C(0, 4), 0.9 * y1_4)));
  // masks: 1 up to and including the first end
  const double m1[kB] = {1, 0, 1, 1, 1};
  for (int i = 0; i < kB; ++i) {
    CHECK(Mk(0, i) == 1.0);
    CHECK(Mk(1, i) == m1[i]);
  }
}

TEST_CASE("one-step targets (nstep 1): the cost target bootstraps from the cost critics") {
  Fcsrl<double> a(kObs, kAct, small(1, 2), 5);
  const SeqBatch<double> b = windows(2, {"..", "t.", ".r", "r.", ".."}, 6);
  a.targets(b);
  for (int i = 0; i < kB; ++i) {
    const double d = b.term(b.row(0, i));
    CHECK(a.reward_target()(i) == doctest::Approx(b.r(b.row(0, i)) + 0.5 * (1 - d) * a.bootstrap_reward()(i, 0)));
    CHECK(a.cost_target()(i) == doctest::Approx(b.c(b.row(0, i)) + 0.5 * (1 - d) * a.bootstrap_cost()(i, 0)));
    CHECK(a.reward_bootstrap_rows()[size_t(i)] == b.row(0, i));
  }
  // the cost bootstrap is the max over the cost ensemble at the smoothed target action,
  // not a reward critic's value: the ensembles differ
  CHECK((a.bootstrap_cost() - a.bootstrap_reward()).norm() > 1e-6);
}

TEST_CASE("representation losses by hand: zero head → L_feas = log n, zero predictor → L_dyn = 0") {
  Fcsrl<double> a(kObs, kAct, small(), 7);
  const SeqBatch<double> b = windows(3, {"...", "...", "...", "...", "..."}, 8);
  auto& head = a.head().net;
  head.W(head.layers() - 1).setZero();
  head.bias().setZero();
  a.predictor().net.W(0).setZero();
  a.targets(b);
  // every target lies inside the buckets (costs 0..3 and f̄ of a zero head = symexp(1))
  const double loss = a.encoder_loss(b, false);
  CHECK(a.last_feasibility_loss() == doctest::Approx(std::log(7.0)).epsilon(1e-12));
  CHECK(a.last_dynamics_loss() == 0.0);
  CHECK(loss == doctest::Approx(std::log(7.0)).epsilon(1e-12));
}

TEST_CASE("representation losses recomputed from the networks") {
  Fcsrl<double> a(kObs, kAct, small(), 9);
  const SeqBatch<double> b = windows(3, {"...", ".r.", "t..", "...", "..t"}, 10);
  a.targets(b);
  const double loss = a.encoder_loss(b, false);
  // unroll by hand
  const int H = 2;
  const M z0 = a.encoder().zs(b.x);
  M zin(kB, 4 + kAct);
  zin << z0, b.u.topRows(kB);
  const M z1 = a.encoder().zsa_net.net.forward(zin, 7);
  zin << z1, b.u.middleRows(kB, kB);
  const M z2 = a.encoder().zsa_net.net.forward(zin, 8);
  double ldyn = 0, lfeas = 0;
  for (int h = 0; h < H; ++h) {
    const M& z = h == 0 ? z1 : z2;
    const M p = a.predictor().net.forward(a.projector().net.forward(z, 7), 7);
    const M zt = a.fixed_encoder().zs(b.x2.middleRows(Eigen::Index(h) * kB, kB));
    const M t = a.projector().net.forward(zt, 8);
    const M logits = a.head().net.forward(z, 7);
    for (int i = 0; i < kB; ++i) {
      const double m = a.mask()(Eigen::Index(h) * kB + i);
      const double c = p.row(i).dot(t.row(i)) / (std::max(p.row(i).norm(), 1e-3) * std::max(t.row(i).norm(), 1e-3));
      ldyn -= m * c / (H * kB);
      int kb, ka;
      double wb, wa;
      a.twohot().encode(a.feasibility_target()(Eigen::Index(h) * kB + i), kb, wb, ka, wa);
      const double lse = std::log(logits.row(i).array().exp().sum());
      lfeas -= m * (wb * (logits(i, kb) - lse) + wa * (logits(i, ka) - lse)) / (H * kB);
    }
  }
  CHECK(a.last_dynamics_loss() == doctest::Approx(ldyn).epsilon(1e-12));
  CHECK(a.last_feasibility_loss() == doctest::Approx(lfeas).epsilon(1e-12));
  CHECK(loss == doctest::Approx(0.5 * ldyn + lfeas).epsilon(1e-12));
}

TEST_CASE("FCSRL gradients match finite differences: encoder (through the unroll), heads, critics, actor") {
  Settings s = small();
  s.set("train_heads=1", "test");
  Fcsrl<double> a(kObs, kAct, s, 11);
  const SeqBatch<double> b = windows(3, {"...", ".r.", "t..", "...", "..."}, 12);
  a.targets(b);
  a.encoder_loss(b, true);
  for (auto* net : {&a.encoder().zs_net.net, &a.encoder().zsa_net.net, &a.head().net, &a.projector().net,
                    &a.predictor().net}) {
    const auto g = net->grads();
    check_grad(net->params(), g, [&] { return a.encoder_loss(b, false); });
  }
  // critic: L = mean_B Σ_k (Q_k − y)²; the gradient of member 0's part
  a.critic_loss(b, true, true);
  for (auto* net : {&a.cost_critic(0).net.net, &a.cost_critic(0).l0.net, &a.cost_critic(1).net.net}) {
    const auto g = net->grads();
    check_grad(net->params(), g, [&] { return a.critic_loss(b, true, false); });
  }
  // actor: L = −(mean Q_r − λ mean Q_c), with dL/du through both the critics' [x, u] input
  // and the fixed encoder's z_sa(z_s, u)
  a.pid().lambda = 0.4;
  a.actor_loss(b, true);
  for (auto* net : {&a.actor().net.net, &a.actor().l0.net}) {
    const auto g = net->grads();
    check_grad(net->params(), g, [&] { return a.actor_loss(b, false); });
  }
}

TEST_CASE("the TD3 variant's optimiser leaves head, projector and predictor at their initialisation") {
  Fcsrl<double> a(kObs, kAct, small(), 13);
  const SeqBatch<double> b = windows(3, {"...", "...", "...", "...", "..."}, 14);
  const auto head0 = a.head().net.params(), proj0 = a.projector().net.params(), zs0 = a.encoder().zs_net.net.params();
  Metrics m;
  for (int k = 0; k < 3; ++k) a.update(b, m);
  CHECK(a.head().net.params() == head0);
  CHECK(a.projector().net.params() == proj0);
  CHECK(a.encoder().zs_net.net.params() != zs0);
  Settings s = small();
  s.set("train_heads=1", "test");
  Fcsrl<double> t(kObs, kAct, s, 13);
  t.update(b, m);
  CHECK(t.head().net.params() != head0);
}

TEST_CASE("FCSRL update: same seed and batch give bit-identical parameters") {
  const SeqBatch<double> b = windows(3, {"...", ".r.", "t..", "...", "..t"}, 16);
  Fcsrl<double> a(kObs, kAct, small(), 15), c(kObs, kAct, small(), 15);
  Metrics m;
  for (int k = 0; k < 4; ++k) a.update(b, m), c.update(b, m);
  auto pa = a.parameters(), pc = c.parameters();
  REQUIRE(pa.size() == pc.size());
  for (size_t k = 0; k < pa.size(); ++k) CHECK(*pa[k].second == *pc[k].second);
  // and with the update's independent networks on two threads
  Settings s2 = small();
  s2.set("threads=2", "test");
  Fcsrl<double> t2(kObs, kAct, s2, 15);
  for (int k = 0; k < 4; ++k) t2.update(b, m);
  auto p2 = t2.parameters();
  for (size_t k = 0; k < pa.size(); ++k) CHECK(*pa[k].second == *p2[k].second);
  // the targets follow at 0.2·τ (encoder) and τ (actor, critics), every actor_delay updates
  Fcsrl<double> d(kObs, kAct, small(), 15);
  const auto enc0 = d.fixed_encoder().zs_net.net.params();
  d.update(b, m);  // update 0: actor step and sync
  const auto& online = d.encoder().zs_net.net.params();
  const auto& fixed = d.fixed_encoder().zs_net.net.params();
  for (size_t i = 0; i < fixed.size(); i += 7)
    CHECK(fixed[i] == doctest::Approx(0.01 * online[i] + 0.99 * enc0[i]).epsilon(1e-12));
  const auto after0 = fixed;
  d.update(b, m);  // update 1: no sync
  CHECK(d.fixed_encoder().zs_net.net.params() == after0);
}

TEST_CASE("FCSRL refuses settings it cannot run with, before building anything") {
  // out of a single setting's range: refused by --set itself
  for (const char* bad : {"z_dim=1", "unroll=0", "nstep=0", "buckets=1", "actor_delay=0"}) {
    CAPTURE(bad);
    Settings s = small();
    CHECK_THROWS_WITH_AS(s.set(bad, "test"), doctest::Contains("is out of range"), UnknownSetting);
  }
  // combinations: refused by the algorithm before it builds anything
  {
    Settings s = small();
    s.set("bucket_high=-3", "test");
    CHECK_THROWS_WITH_AS(Fcsrl<double>(kObs, kAct, s, 1), doctest::Contains("fcsrl: needs"), UnknownSetting);
  }
  Settings s = small(1, 1);  // a window of one entry has no feasibility chain
  CHECK_THROWS_AS(Fcsrl<double>(kObs, kAct, s, 1), UnknownSetting);
}

TEST_CASE("PID input: the episode cost by default, the actor's mean Q_c with lambda_by_q") {
  const SeqBatch<double> b = windows(3, {"...", "...", "...", "...", "..."}, 18);
  for (int by_q : {0, 1}) {
    CAPTURE(by_q);
    Settings s = small();
    s.set("lambda_by_q=" + std::to_string(by_q), "test");
    s.set("kp=1", "test");  // λ = clip(e, 0, 0.75) with K_I = K_D = 0
    s.set("ki=0", "test");
    s.set("kd=0", "test");
    Fcsrl<double> a(kObs, kAct, s, 19);
    a.targets(b);
    a.actor_loss(b, false);
    const double qc = a.last_actor_qc();
    a.lagrange_update(0.3);  // cost limit 0: e = 0.3, or the mean Q_c
    CHECK(a.lambda() == doctest::Approx(std::clamp(by_q ? qc : 0.3, 0.0, 0.75)));
    CHECK(std::clamp(qc, 0.0, 0.75) != doctest::Approx(0.3));  // the two inputs are told apart
  }
}
