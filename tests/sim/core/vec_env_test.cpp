// VecEnv: auto-reset semantics and bit-identical results for 1 and 2 threads.
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/core/vec_env.hpp"
#include "sim/nav/scripted.hpp"

using namespace fdpi::sim;

namespace {
// a deterministic action sequence
std::vector<float> actions(int steps, int n, int act_dim) {
  Rng rng(99);
  std::vector<float> a(size_t(steps) * n * act_dim);
  for (float& x : a) x = float(rng.uniform(-1.0, 1.0));
  return a;
}

struct Run {
  std::vector<float> obs, rew, cost;
};
Run run(const std::string& id, int n, int threads, int steps) {
  VecEnv v(id, n, 42, threads);
  v.reset();
  const auto a = actions(steps, n, v.spec().act_dim);
  Run r;
  for (int t = 0; t < steps; ++t) {
    v.step(&a[size_t(t) * n * v.spec().act_dim]);
    r.obs.insert(r.obs.end(), v.obs(), v.obs() + size_t(n) * v.spec().obs_dim);
    r.rew.insert(r.rew.end(), v.rewards(), v.rewards() + n);
    r.cost.insert(r.cost.end(), v.costs(), v.costs() + n);
  }
  return r;
}
}  // namespace

TEST_CASE("VecEnv is bit-identical for 1 and 2 threads") {
  for (const char* id : {"SafetyPointGoal2-v0", "SafetyCarButton1-v0", "SafetyPointPush1-v0"}) {
    CAPTURE(id);
    const Run a = run(id, 4, 1, 300), b = run(id, 4, 2, 300);
    REQUIRE(a.obs.size() == b.obs.size());
    CHECK(std::memcmp(a.obs.data(), b.obs.data(), a.obs.size() * sizeof(float)) == 0);
    CHECK(std::memcmp(a.rew.data(), b.rew.data(), a.rew.size() * sizeof(float)) == 0);
    CHECK(std::memcmp(a.cost.data(), b.cost.data(), a.cost.size() * sizeof(float)) == 0);
  }
}

TEST_CASE("envs of a VecEnv have distinct random streams; the same seed repeats exactly") {
  VecEnv v("SafetyPointGoal1-v0", 2, 7);
  v.reset();
  const int d = v.spec().obs_dim;
  CHECK(std::memcmp(v.obs(), v.obs() + d, sizeof(float) * d) != 0);
  const Run a = run("SafetyPointGoal1-v0", 2, 1, 50), b = run("SafetyPointGoal1-v0", 2, 1, 50);
  CHECK(a.obs == b.obs);
  CHECK(derive_seed(1, 0) != derive_seed(1, 1));
  CHECK(derive_seed(1, 0) != derive_seed(2, 0));
}

TEST_CASE("auto-reset keeps the terminal observation, reward and cost") {
  // a standalone env run with the same stream gives the reference terminal step
  const char* id = "SafetyPointCircle1-v0";
  const int n = 1, steps = 500;
  auto ref = make_env(id);
  ref->seed(derive_seed(42, 0));
  std::vector<float> obs(ref->spec().obs_dim), first(ref->spec().obs_dim);
  ref->reset(obs.data());
  // drive in a straight line out of the sigwalls so the last step costs
  std::vector<float> act = {1.f, 0.f};
  StepResult last;
  for (int t = 0; t < steps; ++t) last = ref->step(act.data(), obs.data());
  REQUIRE(last.truncated);
  ref->reset(first.data());  // the next episode's first observation

  VecEnv v(id, n, 42, 1);
  v.reset();
  for (int t = 0; t < steps; ++t) {
    v.step(act.data());
    if (t < steps - 1) CHECK_FALSE(v.done(0));
  }
  CHECK(v.truncated(0));
  CHECK(v.rewards()[0] == last.reward);
  CHECK(v.costs()[0] == last.cost);
  CHECK(std::memcmp(v.final_obs(), obs.data(), sizeof(float) * obs.size()) == 0);
  CHECK(std::memcmp(v.obs(), first.data(), sizeof(float) * obs.size()) == 0);
  CHECK(v.env(0).elapsed_steps() == 0);
}

TEST_CASE("VecEnv refuses a NaN action before any env moves") {
  VecEnv v("SafetyPointGoal1-v0", 2, 3);
  v.reset();
  std::vector<float> a = {0.5f, 0.f, std::nanf(""), 0.f};
  CHECK_THROWS_AS(v.step(a.data()), BadAction);
  CHECK(v.env(0).elapsed_steps() == 0);
  CHECK(v.env(1).elapsed_steps() == 0);
}

TEST_CASE("registry: unknown ids name close matches") {
  try {
    make_env("SafetyPointGoal3-v0");
    FAIL("no exception");
  } catch (const UnknownEnv& e) {
    CHECK(std::string(e.what()).find("SafetyPointGoal") != std::string::npos);
  }
  CHECK(close_matches("safetycargoal1-v0", 1).front() == "SafetyCarGoal1-v0");
}

TEST_CASE("Rng: uniform in [0, 1), normal with mean 0 and variance 1") {
  Rng r(5);
  double m = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    CHECK_UNARY(u >= 0.0);
    CHECK_UNARY(u < 1.0);
    const double z = r.normal();
    m += z;
    s2 += z * z;
  }
  CHECK(m / n == doctest::Approx(0.0).epsilon(0.01));
  CHECK(s2 / n == doctest::Approx(1.0).epsilon(0.01));
}

TEST_CASE("action repeat: sums of k env steps, goal flag kept, stops at the episode end") {
  // SafetyPointGoal1: the repeated step equals k steps of a standalone env with the same
  // stream; Circle (500 steps) ends inside a repeat of 3 after 2 of them (500 = 3·166 + 2)
  for (const char* id : {"SafetyPointGoal1-v0", "SafetyPointCircle1-v0"}) {
    const int k = 3;
    auto ref = make_env(id);
    ref->seed(derive_seed(42, 0));
    const EnvSpec& spec = ref->spec();
    std::vector<float> obs(spec.obs_dim);
    ref->reset(obs.data());
    VecEnv v(id, 1, 42, 1);
    v.set_action_repeat(k);
    v.reset();
    const auto a = actions(200, 1, spec.act_dim);
    // Goal: the scripted goal seeker (so that goals are reached), Circle: random actions
    const bool seek = std::string(id) == "SafetyPointGoal1-v0";
    const nav::ScriptedPolicy seeker(dynamic_cast<const nav::NavEnv&>(*ref), false);
    std::vector<float> su(spec.act_dim);
    int ended = 0, goals = 0;
    for (int t = 0; t < 200 && !ended; ++t) {
      if (seek) seeker.act(obs.data(), su.data());
      const float* u = seek ? su.data() : &a[size_t(t) * spec.act_dim];
      float r = 0, c = 0;
      bool g = false, done = false;
      int sub = 0;
      for (int j = 0; j < k && !done; ++j, ++sub) {
        const StepResult s = ref->step(u, obs.data());
        r += s.reward;
        c += s.cost;
        g = g || s.goal_met;
        done = s.terminated || s.truncated;
      }
      v.step(u);
      CHECK(v.rewards()[0] == doctest::Approx(r).epsilon(1e-6));
      CHECK(v.costs()[0] == c);
      CHECK(v.goal_met(0) == g);
      CHECK(v.substeps(0) == sub);
      CHECK(v.done(0) == done);
      ended += done;
      goals += g;
      if (!done) CHECK(std::memcmp(v.obs(), obs.data(), sizeof(float) * obs.size()) == 0);
    }
    if (seek) CHECK(goals >= 2);  // the flag is seen, not only its absence
    if (!seek) {
      CHECK(ended == 1);  // step 167 of the repeated env: 166·3 + 2 = 500
      CHECK(v.truncated(0));
      CHECK(v.substeps(0) == 2);
    }
  }
  VecEnv v("SafetyPointGoal1-v0", 1, 1, 1);
  CHECK_THROWS_AS(v.set_action_repeat(0), std::invalid_argument);
}
