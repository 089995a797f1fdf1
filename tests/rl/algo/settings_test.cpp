// Every setting of every algorithm's trial has a type and a range: each boundary is
// accepted, a step past it refused with the range in the message; integers refuse
// fractions, flags refuse anything but 0 and 1; every default lies inside its range.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "rl/algo/registry.hpp"
#include "rl/train/trial_settings.hpp"

using namespace fdpi::rl;

namespace {
std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
bool accepted(Settings s, const std::string& key, double v) {
  try {
    s.set(key + "=" + num(v), "test");
    return s[key] == v;
  } catch (const UnknownSetting&) {
    return false;
  }
}
}  // namespace

TEST_CASE("every setting's range boundaries are accepted and refused as documented") {
  int checked = 0;
  for (const auto& a : algorithms()) {
    const Settings s = trial_settings(a.id);
    for (const auto& [key, def] : s.values()) {
      CAPTURE(a.id);
      CAPTURE(key);
      const Range& r = s.range(key);
      CHECK(r.contains(def));
      if (r.kind == Range::Kind::Flag) {
        CHECK(accepted(s, key, 0));
        CHECK(accepted(s, key, 1));
        CHECK_FALSE(accepted(s, key, 0.5));
        CHECK_FALSE(accepted(s, key, 2));
        CHECK_FALSE(accepted(s, key, -1));
        ++checked;
        continue;
      }
      // a step past each end: 1 for integers, a relative 1e-9 (at least 1e-12) for reals
      auto past = [&](double x, double dir) {
        if (r.kind == Range::Kind::Int) return x + dir;
        return x + dir * std::max(1e-12, std::abs(x) * 1e-9);
      };
      CHECK(accepted(s, key, r.lo) == !r.lo_open);
      CHECK(accepted(s, key, r.hi) == !r.hi_open);
      CHECK_FALSE(accepted(s, key, past(r.lo, -1)));
      CHECK_FALSE(accepted(s, key, past(r.hi, +1)));
      if (r.lo_open) CHECK(accepted(s, key, past(r.lo, +1)));
      if (r.hi_open) CHECK(accepted(s, key, past(r.hi, -1)));
      if (r.kind == Range::Kind::Int) CHECK_FALSE(accepted(s, key, r.lo + 0.5));
      ++checked;
    }
  }
  CHECK(checked > 300);
}

TEST_CASE("a refused setting names its range; malformed and non-finite values are refused") {
  Settings s = trial_settings("sac");
  CHECK_THROWS_WITH_AS(s.set("gamma=1.01", "sac"), doctest::Contains("must be a real in [0, 1]"), UnknownSetting);
  CHECK_THROWS_WITH_AS(s.set("hidden=0", "sac"), doctest::Contains("must be an integer in [1, 16384]"), UnknownSetting);
  CHECK_THROWS_WITH_AS(s.set("lr=0", "sac"), doctest::Contains("must be a real in (0, 1]"), UnknownSetting);
  CHECK_THROWS_WITH_AS(s.set("threads=-2", "sac"), doctest::Contains("integer in [1, 256]"), UnknownSetting);
  CHECK_THROWS_WITH_AS(s.set("checkpoint_at_eval=2", "sac"), doctest::Contains("0 or 1"), UnknownSetting);
  CHECK_THROWS_AS(s.set("lr=nan", "sac"), UnknownSetting);
  CHECK_THROWS_AS(s.set("lr=1e-3x", "sac"), UnknownSetting);
  CHECK_THROWS_AS(s.set_value("gamma", 2.0, "sac"), UnknownSetting);  // config.json read back: same checks
  CHECK(s["gamma"] == 0.99);                                          // nothing changed by a refusal
}

TEST_CASE("the memory estimate grows with the replay and the networks") {
  const Settings s = trial_settings("sac-fdpi");
  std::string d;
  const double base = trial_memory_bytes("sac-fdpi", 60, 2, s, d);
  // the default 2e6-entry replay of PointGoal1: (2·60 + 2 + 5)·4 + 2 bytes per entry
  Settings big = s;
  big.set("buffer=4e6", "t");
  CHECK(trial_memory_bytes("sac-fdpi", 60, 2, big, d) - base == doctest::Approx(2e6 * 510).epsilon(1e-9));
  Settings wide = s;
  wide.set("hidden=4096", "t");
  // eight critics with targets, gradients and Adam moments: about 40 · 4096² floats more
  CHECK(trial_memory_bytes("sac-fdpi", 60, 2, wide, d) - base > 40.0 * 4096 * 4096 * 4);
  CHECK(d.find("networks") != std::string::npos);
}
