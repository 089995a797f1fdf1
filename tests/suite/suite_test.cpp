// The suite: campaign parsing and grid expansion, stable ids, bad campaign files refused
// with line and reason; the scores' arithmetic against hand values, the t quantiles, the
// normalisation guard and the bootstrap on a known case; the SVG writer's output parses.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "suite/campaign/campaign.hpp"
#include "suite/plot/svg_plot.hpp"
#include "sim/core/rng.hpp"
#include "suite/score/score.hpp"

using namespace fdpi::suite;

namespace {
const char* kGood = R"(
name = "t"
purpose = "a test"
algos = ["ppo", "sac-fdpi"]
envs = ["SafetyPointGoal1-v0", "SafetyHopperVelocity-v1"]
seeds = 3
steps = 5000
[set]
hidden = 32
eval_episodes = 2
[algo.sac-fdpi]
warmup = 100
[env.SafetyHopperVelocity-v1]
hidden = 64
)";

std::string refused(const std::string& text) {
  try {
    parse_campaign(text, "c.toml");
  } catch (const CampaignError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("campaign: the grid expands algos x envs x seeds with the settings layered") {
  const Campaign c = parse_campaign(kGood, "c.toml");
  REQUIRE(c.trials.size() == 2 * 2 * 3);
  CHECK(c.seeds == std::vector<uint64_t>{0, 1, 2});
  const TrialSpec& first = c.trials[0];
  CHECK(first.algo == "ppo");
  CHECK(first.env == "SafetyPointGoal1-v0");
  CHECK(first.sets.at("hidden") == 32);
  CHECK(first.sets.count("eval_episodes") == 0);  // PPO has no such setting: not applied
  CHECK(first.sets.count("warmup") == 0);
  const TrialSpec& hop = c.trials[3];  // ppo on Hopper
  CHECK(hop.env == "SafetyHopperVelocity-v1");
  CHECK(hop.sets.at("hidden") == 64);  // the env's table comes last
  const TrialSpec& fd = c.trials[6];
  CHECK(fd.algo == "sac-fdpi");
  CHECK(fd.sets.at("warmup") == 100);
  CHECK(fd.sets.at("eval_episodes") == 2);
  // ids: stable (a fixed hash of the identity), distinct, and changed by any setting
  std::set<std::string> ids;
  for (const auto& t : c.trials) ids.insert(t.id);
  CHECK(ids.size() == c.trials.size());
  CHECK(first.id == trial_id("ppo", "SafetyPointGoal1-v0", 0, 5000, {{"hidden", 32}}));
  CHECK(first.id != trial_id("ppo", "SafetyPointGoal1-v0", 0, 5000, {{"hidden", 33}}));
  CHECK(first.id != trial_id("ppo", "SafetyPointGoal1-v0", 1, 5000, {{"hidden", 32}}));
  CHECK(first.id.size() == 12);
  CHECK(first.folder() == "ppo-SafetyPointGoal1-v0-s0-" + first.id);
  const auto args = fd.run_args();
  CHECK(args[0] == "run");
  CHECK(std::find(args.begin(), args.end(), "warmup=100") != args.end());
  // the same text gives the same ids
  CHECK(parse_campaign(kGood, "other.toml").trials[5].id == c.trials[5].id);
}

TEST_CASE("campaign: bad files are refused with the line and the reason") {
  CHECK(refused("name = \"x\"\nalgos = [\"ppo\"\n").find("c.toml:") == 0);  // malformed TOML
  CHECK(refused("name = \"x\"\nalgos = [\"ppo\"\n").find("malformed TOML") != std::string::npos);
  const std::string base = "name = \"x\"\nalgos = [\"ppo\"]\nenvs = [\"SafetyPointGoal1-v0\"]\nseeds = 1\nsteps = 10\n";
  CHECK(refused(base + "colour = 3\n").find("c.toml:6: unknown key 'colour'") == 0);
  CHECK(refused("name = \"x\"\nalgos = [\"pop\"]\nenvs = [\"SafetyPointGoal1-v0\"]\nseeds = 1\nsteps = 10\n")
            .find("c.toml:2: unknown algorithm 'pop'") == 0);
  CHECK(refused("name = \"x\"\nalgos = [\"ppo\"]\nenvs = [\"SafetyPointGoal9-v0\"]\nseeds = 1\nsteps = 10\n")
            .find("c.toml:3: unknown env 'SafetyPointGoal9-v0'") == 0);
  CHECK(refused("name = \"x\"\nalgos = []\nenvs = [\"SafetyPointGoal1-v0\"]\nseeds = 1\nsteps = 10\n")
            .find("the grid is empty") != std::string::npos);
  CHECK(refused(base + "[set]\nhidden = 0\n").find("out of range") != std::string::npos);
  CHECK(refused(base + "[set]\nnot_a_setting = 1\n").find("c.toml:7: no algorithm of the campaign has the setting") == 0);
  CHECK(refused(base + "[algo.ppo]\nwarmup = 5\n").find("'warmup' is not a setting of ppo") != std::string::npos);
  CHECK(refused(base + "[algo.sac]\nwarmup = 5\n").find("does not run") != std::string::npos);
  CHECK(refused("algos = [\"ppo\"]\n").find("needs 'name'") != std::string::npos);
  CHECK(refused(base.substr(0, base.find("steps")) + "steps = -4\n").find("steps must be") != std::string::npos);
}

TEST_CASE("campaign: an algorithm's own envs and seeds") {
  const std::string base = "name = \"x\"\nalgos = [\"ppo\", \"sac-lag\"]\n"
                           "envs = [\"SafetyPointGoal1-v0\", \"SafetyPointCircle1-v0\"]\nseeds = 3\nsteps = 10\n";
  const Campaign c = parse_campaign(base + "[algo.sac-lag]\nenvs = [\"SafetyPointCircle1-v0\"]\nseeds = [4, 7]\nwarmup = 5\n",
                                    "c.toml");
  REQUIRE(c.trials.size() == 2 * 3 + 1 * 2);
  CHECK(c.envs_of("ppo").size() == 2);
  CHECK(c.seeds_of("ppo") == std::vector<uint64_t>{0, 1, 2});
  CHECK(c.envs_of("sac-lag") == std::vector<std::string>{"SafetyPointCircle1-v0"});
  CHECK(c.seeds_of("sac-lag") == std::vector<uint64_t>{4, 7});
  int sac = 0;
  for (const auto& t : c.trials)
    if (t.algo == "sac-lag") {
      ++sac;
      CHECK(t.env == "SafetyPointCircle1-v0");
      CHECK((t.seed == 4 || t.seed == 7));
      CHECK(t.sets.at("warmup") == 5);
      CHECK(t.sets.count("envs") == 0);
    }
  CHECK(sac == 2);
  // a count works as at the top
  CHECK(parse_campaign(base + "[algo.sac-lag]\nseeds = 5\n", "c.toml").trials.size() == 2 * 3 + 2 * 5);
  // refused: an env the campaign does not run, an empty list, a seed twice, a bad count
  CHECK(refused(base + "[algo.ppo]\nenvs = [\"SafetyCarGoal1-v0\"]\n").find("not in the campaign's envs") !=
        std::string::npos);
  CHECK(refused(base + "[algo.ppo]\nenvs = []\n").find("at least one env") != std::string::npos);
  CHECK(refused(base + "[algo.ppo]\nseeds = [1, 1]\n").find("names seed 1 twice") != std::string::npos);
  CHECK(refused(base + "[algo.ppo]\nseeds = 0\n").find("algo.ppo.seeds must be a count") != std::string::npos);
  CHECK(refused(base + "[algo.ppo]\nenvs = \"SafetyPointGoal1-v0\"\n").find("must be an array of strings") !=
        std::string::npos);
}

TEST_CASE("scores: last 10 %, Student t, by hand") {
  // 25 rows: the last ceil(25/10) = 3 are averaged
  std::vector<double> r(25), c(25);
  for (int i = 0; i < 25; ++i) r[i] = i, c[i] = 100 - i;
  const TrialScore s = score_rows(r, c);
  CHECK(s.rows == 3);
  CHECK(s.ret == doctest::Approx(23));
  CHECK(s.cost == doctest::Approx(77));
  CHECK(score_rows({5}, {1}).ret == 5);
  CHECK(t975(1) == doctest::Approx(12.706));
  CHECK(t975(4) == doctest::Approx(2.776));
  CHECK(t975(60) == doctest::Approx(2.000).epsilon(0.002));    // the table: 2.000
  CHECK(t975(120) == doctest::Approx(1.980).epsilon(0.002));   // 1.980
  // three seeds 1, 2, 6: mean 3, sd √7, CI = t(2)·√7/√3 = 4.303·1.5275
  std::vector<TrialScore> v;
  for (double x : {1.0, 2.0, 6.0}) {
    TrialScore t;
    t.algo = "a", t.env = "e", t.ret = x, t.cost = 2 * x;
    v.push_back(t);
  }
  const Cells cells = cells_of(v);
  const Cell& k = cells.at({"a", "e"});
  CHECK(k.ret == doctest::Approx(3));
  CHECK(k.ret_ci == doctest::Approx(4.303 * std::sqrt(7.0 / 3.0)));
  CHECK(k.cost_ci == doctest::Approx(2 * 4.303 * std::sqrt(7.0 / 3.0)));
}

TEST_CASE("normalisation: ratios to the normaliser, a zero cost guarded, the bootstrap on a known case") {
  auto add = [](std::vector<TrialScore>& v, const char* a, const char* e, double r, double c) {
    TrialScore t;
    t.algo = a, t.env = e, t.ret = r, t.cost = c;
    v.push_back(t);
  };
  std::vector<TrialScore> v;
  add(v, "ppo", "e1", 10, 4);
  add(v, "ppo", "e1", 10, 4);
  add(v, "ppo", "e2", 20, 0);  // a normaliser cost of 0: e2 leaves the cost average
  add(v, "ppo", "e2", 20, 0);
  add(v, "x", "e1", 5, 1);
  add(v, "x", "e1", 5, 1);
  add(v, "x", "e2", 30, 3);
  add(v, "x", "e2", 30, 3);
  NormaliseOptions o;
  o.bootstrap = 200;
  const Normalised n = normalise(cells_of(v), o);
  const Aggregate& x = n.by_algo.at("x");
  CHECK(x.ret == doctest::Approx((0.5 + 1.5) / 2));
  CHECK(x.cost == doctest::Approx(0.25));
  CHECK(x.envs_ret == 2);
  CHECK(x.envs_cost == 1);
  CHECK(x.left_out.size() == 1);
  CHECK(x.left_out[0].find("e2: the normaliser's cost is 0") == 0);
  // identical seeds: every resample gives the same aggregate, so the CI collapses onto it
  CHECK(x.ret_lo == doctest::Approx(x.ret));
  CHECK(x.ret_hi == doctest::Approx(x.ret));
  CHECK(n.by_algo.at("ppo").ret == doctest::Approx(1));
  CHECK(n.formula.find("C / C_norm") != std::string::npos);
  // Safety Gym's form: max(0, C − d)/max(ε, C_norm − d), defined on e2 too
  o.safety_gym = true;
  const Normalised g = normalise(cells_of(v), o);
  CHECK(g.by_algo.at("x").envs_cost == 2);
  CHECK(g.formula.find("max(0, C - d)") != std::string::npos);
  // a spread case: x's seeds differ; the CI brackets the estimate and is not degenerate
  std::vector<TrialScore> w = v;
  w[4].ret = 1, w[5].ret = 9;  // e1 mean still 5
  NormaliseOptions o2;
  o2.bootstrap = 4000;
  const Normalised ny = normalise(cells_of(w), o2);
  const Aggregate& y = ny.by_algo.at("x");
  CHECK(y.ret == doctest::Approx(1.0));
  CHECK(y.ret_lo < y.ret);
  CHECK(y.ret_hi > y.ret);
  // two seeds 1 and 9 → resampled e1 means 1, 5, 9 w.p. ¼, ½, ¼: aggregate (m/10 + 1.5)/2
  // ∈ {0.8, 1.0, 1.2}; the 2.5 % and 97.5 % points are 0.8 and 1.2
  CHECK(y.ret_lo == doctest::Approx(0.8));
  CHECK(y.ret_hi == doctest::Approx(1.2));
}

TEST_CASE("the SVG chart is well-formed and carries its series") {
  plot::Chart c;
  c.title = "a < b & c";
  plot::Series s;
  s.x = {0, 1, 2};
  s.y = {1, 3, 2};
  s.lo = {0, 2, 1};
  s.hi = {2, 4, 3};
  s.label = "curve";
  c.series.push_back(s);
  plot::Series p;
  p.kind = plot::Series::Kind::Points;
  p.x = {1};
  p.y = {2};
  p.xlo = {0.5};
  p.xhi = {1.5};
  p.label = "point";
  c.series.push_back(p);
  const std::string svg = plot::to_svg(c);
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(svg.find("a &lt; b &amp; c") != std::string::npos);  // escaped
  CHECK(svg.find("<path") != std::string::npos);
  CHECK(svg.find("<circle") != std::string::npos);
  CHECK(svg.rfind("</svg>") != std::string::npos);
  // every opened element is closed or self-closed: count the tags
  size_t open = 0, close = 0, self = 0;
  for (size_t i = 0; (i = svg.find('<', i)) != std::string::npos; ++i) {
    if (svg.compare(i, 2, "<?") == 0) continue;
    if (svg[i + 1] == '/') ++close;
    else {
      const size_t end = svg.find('>', i);
      if (svg[end - 1] == '/') ++self;
      else ++open;
    }
  }
  CHECK(open == close);
}

#include "suite/args.hpp"
#include "suite/paths.hpp"
#include "suite/score/paradox.hpp"
#include "suite/score/regress.hpp"

namespace {
// 10 seeds per cell drawn around the given means (a fixed stream per call), seeds first_seed ..
// first_seed + 9: two calls with different first seeds are disjoint seed sets (an unpaired
// comparison), with the same first seed a paired one of independent draws
std::vector<TrialScore> campaign(uint64_t stream, double x_ret, double x_cost, uint64_t first_seed = 0) {
  fdpi::sim::Rng r(stream);
  std::vector<TrialScore> v;
  for (const char* env : {"e1", "e2"})
    for (int s = 0; s < 10; ++s) {
      TrialScore p;
      p.algo = "ppo", p.env = env, p.seed = first_seed + s, p.ret = 10 + r.normal(), p.cost = 5 + 0.5 * r.normal();
      v.push_back(p);
      TrialScore x;
      x.algo = "x", x.env = env, x.seed = first_seed + s, x.ret = x_ret + r.normal(), x.cost = x_cost + 0.3 * r.normal();
      v.push_back(x);
    }
  return v;
}

RegressOptions opts(double tol_ret, double tol_cost) {
  RegressOptions o;
  o.tol_ret = tol_ret, o.tol_cost = tol_cost;
  return o;
}
RegressLine line_of(const RegressResult& r, const std::string& algo) {
  for (const auto& l : r.lines)
    if (l.algo == algo) return l;
  throw std::runtime_error("no line for " + algo);
}
}  // namespace

TEST_CASE("regress: Student's t and Holm's step-down, by hand") {
  CHECK(normal_quantile(0.5) == doctest::Approx(0).epsilon(1e-12));
  CHECK(normal_quantile(0.975) == doctest::Approx(1.959964).epsilon(1e-6));
  CHECK(normal_quantile(0.8) == doctest::Approx(0.841621).epsilon(1e-6));
  // the table: t_{0.975, 10} = 2.228, t_{0.995, 5} = 4.032, t_{0.8, 20} = 0.860
  CHECK(t_quantile(0.975, 10) == doctest::Approx(2.228).epsilon(1e-3));
  CHECK(t_quantile(0.995, 5) == doctest::Approx(4.032).epsilon(1e-3));
  CHECK(t_quantile(0.8, 20) == doctest::Approx(0.860).epsilon(1e-3));
  CHECK(t_upper(2.228, 10) == doctest::Approx(0.025).epsilon(1e-3));
  CHECK(t_upper(0, 7) == doctest::Approx(0.5));
  CHECK(t_upper(1.959964, std::numeric_limits<double>::infinity()) == doctest::Approx(0.025).epsilon(1e-6));
  // Holm at 5 %: sorted 0.005 <= 0.05/4, 0.01 <= 0.05/3, then 0.03 > 0.05/2 stops (0.04 too)
  CHECK(holm({0.01, 0.04, 0.03, 0.005}, 0.05) == std::vector<bool>{true, false, false, true});
  // Bonferroni (0.05/3 each) would reject only the 0.011; Holm also the 0.02 (<= 0.05/2)
  CHECK(holm({0.02, 0.011, 0.3}, 0.05) == std::vector<bool>{true, true, false});
  CHECK(holm({0.6, 0.02, 0.011}, 0.05) == std::vector<bool>{false, true, true});
  CHECK(holm({std::nan(""), 0.001}, 0.05) == std::vector<bool>{false, true});  // untestable: never rejected
}

TEST_CASE("regress: the curve-mean statistic is the mean of every evaluation row") {
  const TrialScore s = score_all_rows({1, 2, 3, 10}, {0, 0, 4, 8});
  CHECK(s.ret == doctest::Approx(4));
  CHECK(s.cost == doctest::Approx(3));
  CHECK(s.rows == 4);
  CHECK_THROWS(score_all_rows({}, {}));
}

TEST_CASE("regress: no false alarm on fresh seeds; a return drop and a cost rise are caught") {
  const auto ref = campaign(1, 8, 2);
  // the unchanged algorithm with a disjoint set of seeds (another stream): passes, unpaired
  const RegressResult same = regress(campaign(2, 8, 2, 100), ref, opts(0.1, 0.1));
  CHECK_FALSE(same.failed);
  REQUIRE(same.lines.size() == 2);
  for (const auto& l : same.lines) {
    CHECK_FALSE(l.ret.paired);
    CHECK(l.ret.lo < 0.1);
    CHECK(l.ret.hi > -0.1);
  }
  CHECK(same.comparisons == 4);
  CHECK(same.level == doctest::Approx(0.0125));
  // the same seeds: paired
  CHECK(line_of(regress(campaign(2, 8, 2), ref, opts(0.1, 0.1)), "x").cost.paired);
  // x's return down 30 % (normalised 0.8 -> 0.56): caught, and its per-env moves warned about
  const RegressResult drop = regress(campaign(3, 5.6, 2, 100), ref, opts(0.1, 0.1));
  CHECK(drop.failed);
  const RegressLine& x = line_of(drop, "x");
  CHECK(x.ret.flagged);
  CHECK_FALSE(x.cost.flagged);
  CHECK(x.ret.diff == doctest::Approx(-0.24).epsilon(0.2));
  CHECK(x.ret.p < 0.0125);
  CHECK(std::any_of(drop.warnings.begin(), drop.warnings.end(),
                    [](const std::string& w) { return w.find("x on e1: return moved") == 0; }));
  // x's cost up from 0.4 to 0.8 of PPO's: caught
  CHECK(line_of(regress(campaign(4, 8, 4, 100), ref, opts(0.1, 0.1)), "x").cost.flagged);
  // a move smaller than the tolerance is not a regression
  CHECK_FALSE(regress(campaign(5, 7.8, 2.1, 100), ref, opts(0.1, 0.1)).failed);
  // the same numbers on both sides (e.g. the same binary on the same platform): no spread, no alarm
  const RegressResult self = regress(ref, ref, opts(0, 0));
  CHECK_FALSE(self.failed);
  CHECK(line_of(self, "x").cost.p == 1);
  // a cell missing from the campaign is said
  auto partial = campaign(6, 8, 2, 100);
  partial.erase(std::remove_if(partial.begin(), partial.end(),
                               [](const TrialScore& t) { return t.algo == "x" && t.env == "e2"; }),
                partial.end());
  const RegressResult miss = regress(partial, ref, opts(0.1, 0.1));
  CHECK(std::any_of(miss.warnings.begin(), miss.warnings.end(),
                    [](const std::string& w) { return w.find("x on e2: in the reference, not in this campaign") == 0; }));
  REQUIRE(miss.missing.size() == 1);
  CHECK(miss.missing[0] == "x on e2");
  CHECK(regress(campaign(6, 8, 2), ref, opts(0.1, 0.1)).missing.empty());
}

TEST_CASE("regress: two-sided, a move either way is flagged and its direction said") {
  const auto ref = campaign(1, 8, 2);
  RegressOptions both = opts(0.1, 0.1);
  both.two_sided_ret = both.two_sided_cost = true;
  // x's return up 30 % (normalised 0.8 -> 1.04), disjoint seeds: one-sided it is no regression
  // (p near 1), two-sided it is a change in the better direction
  const auto up = campaign(3, 10.4, 2, 100);
  const RegressLine one = line_of(regress(up, ref, opts(0.1, 0.1)), "x");
  const RegressResult two_r = regress(up, ref, both);
  const RegressLine two = line_of(two_r, "x");
  CHECK(one.ret.p > 0.99);
  CHECK_FALSE(one.ret.flagged);
  CHECK(two.ret.flagged);
  CHECK_FALSE(two.ret.worse);
  CHECK(two_r.failed);
  CHECK_FALSE(two_r.regressed);
  // by hand: p = 2 P(T > (diff - tol) / se), the bounds at Holm's first level over two tails
  CHECK(two.ret.p == doctest::Approx(2 * t_upper((two.ret.diff - 0.1) / two.ret.se, two.ret.df)));
  const double q = t_quantile(1 - 0.0125 / 2, two.ret.df);
  CHECK(two.ret.hi - two.ret.diff == doctest::Approx(q * two.ret.se));
  // a drop: the same direction one-sided and two-sided, p doubled
  const auto down = campaign(3, 5.6, 2, 100);
  const RegressLine d1 = line_of(regress(down, ref, opts(0.1, 0.1)), "x"), d2 = line_of(regress(down, ref, both), "x");
  CHECK(d2.ret.worse);
  CHECK(d2.ret.p == doctest::Approx(2 * d1.ret.p));
  CHECK(regress(down, ref, both).regressed);
  // a cost drop two-sided: flagged, the better direction; no move: p 1 both ways
  CHECK_FALSE(line_of(regress(campaign(4, 8, 0.8, 100), ref, both), "x").cost.worse);
  CHECK(line_of(regress(campaign(4, 8, 0.8, 100), ref, both), "x").cost.flagged);
  CHECK(line_of(regress(ref, ref, both), "x").cost.p == 1);
  // each test its own sides: the return two-sided, the cost one-sided (a cost drop is no alarm)
  RegressOptions mixed = opts(0.1, 0.1);
  mixed.two_sided_ret = true;
  CHECK(line_of(regress(up, ref, mixed), "x").ret.flagged);
  CHECK_FALSE(line_of(regress(campaign(4, 8, 0.8, 100), ref, mixed), "x").cost.flagged);
  CHECK(line_of(regress(campaign(4, 8, 4, 100), ref, mixed), "x").cost.flagged);
  // the power two-sided: the quantile at alpha / 2m
  const RegressLine self = line_of(regress(ref, ref, both), "x"), self1 = line_of(regress(ref, ref, opts(0.1, 0.1)), "x");
  const double se0 = (self1.cost.mde - 0.1) / (t_quantile(1 - 0.0125, 36) + t_quantile(0.8, 36));
  CHECK(self.cost.mde > self1.cost.mde);
  CHECK(self.cost.mde - 0.1 == doctest::Approx((t_quantile(1 - 0.0125 / 2, 36) + t_quantile(0.8, 36)) * se0).epsilon(0.01));
}

TEST_CASE("regress: a campaign of some algorithms decides as the full one with the others unchanged") {
  // the reference: ppo and x (campaign()), the campaign: x alone with its cost raised, or x with
  // the reference's own ppo scores beside it (p = 1 for them): the same Holm family (m = 4), the
  // same verdicts, at every shift
  const auto ref = campaign(1, 8, 2);
  int in_window = 0;  // shifts whose p lies where a family of 2 would reject and one of 4 not
  for (int k = 0; k <= 60; ++k) {
    const double up = 0.01 * k;
    auto x_only = campaign(2, 8, 2 + up);
    x_only.erase(std::remove_if(x_only.begin(), x_only.end(), [](const TrialScore& t) { return t.algo != "x"; }),
                 x_only.end());
    auto full = x_only;
    for (const auto& t : ref)
      if (t.algo == "ppo") full.push_back(t);
    const RegressResult a = regress(x_only, ref, opts(0, 0)), b = regress(full, ref, opts(0, 0));
    CHECK(a.comparisons == 4);
    CHECK(a.level == doctest::Approx(0.0125));
    CHECK(line_of(a, "x").cost.p == doctest::Approx(line_of(b, "x").cost.p));
    CHECK(line_of(a, "x").cost.flagged == line_of(b, "x").cost.flagged);
    const double p = line_of(a, "x").cost.p;
    in_window += p > 0.0125 && p <= 0.025;
  }
  CHECK(in_window > 0);
}

TEST_CASE("regress: pairing by seed removes the seeds' shared spread") {
  // every seed has its own level (sd 1.0 around x's cost 2, the same on both sides: initial
  // networks, warm-up data and layouts), plus a small own noise (sd 0.05) per run; the campaign's
  // cost is 0.1 higher (normalised 0.02 of ppo's 5)
  fdpi::sim::Rng r(7);
  std::vector<TrialScore> ref, cur, cur_other_seeds;
  for (const char* env : {"e1", "e2"})
    for (int s = 0; s < 10; ++s) {
      const double level = r.normal();
      for (auto* side : {&ref, &cur}) {
        TrialScore p;
        p.algo = "ppo", p.env = env, p.seed = s, p.ret = 10 + 0.05 * r.normal(), p.cost = 5 + 0.05 * r.normal();
        side->push_back(p);
        TrialScore x;
        x.algo = "x", x.env = env, x.seed = s, x.ret = 8 + 0.05 * r.normal();
        x.cost = 2 + level + 0.05 * r.normal() + (side == &cur ? 0.1 : 0.0);
        side->push_back(x);
      }
    }
  for (auto t : cur) t.seed += 100, cur_other_seeds.push_back(t);
  const RegressLine paired = line_of(regress(cur, ref, opts(0, 0)), "x");
  const RegressLine unpaired = line_of(regress(cur_other_seeds, ref, opts(0, 0)), "x");
  CHECK(paired.cost.paired);
  CHECK_FALSE(unpaired.cost.paired);
  CHECK(paired.cost.diff == doctest::Approx(unpaired.cost.diff));
  CHECK(paired.cost.se < unpaired.cost.se / 5);
  CHECK(paired.cost.flagged);
  CHECK_FALSE(unpaired.cost.flagged);
  // the paired degrees of freedom: 2 envs of 10 pairs with near-equal spreads, about 18
  CHECK(paired.cost.df == doctest::Approx(18).epsilon(0.15));
}

TEST_CASE("regress: a campaign with some of the reference's seeds is paired on those, by hand") {
  // one env; ppo's return 10 on every seed (the yardstick), x's returns per seed: the reference
  // 1, 2, 3, 4, 5 (seeds 0-4), the campaign 1.5, 2.0, 3.5 on seeds 0, 1, 2 (cut short)
  auto side = [](const std::vector<double>& x) {
    std::vector<TrialScore> v;
    for (size_t s = 0; s < x.size(); ++s) {
      TrialScore p;
      p.algo = "ppo", p.env = "e", p.seed = s, p.ret = 10, p.cost = 1;
      v.push_back(p);
      TrialScore t;
      t.algo = "x", t.env = "e", t.seed = s, t.ret = x[s], t.cost = 1;
      v.push_back(t);
    }
    return v;
  };
  const auto ref = side({1, 2, 3, 4, 5}), cur = side({1.5, 2.0, 3.5});
  const RegressLine l = line_of(regress(cur, ref, opts(0, 0)), "x");
  CHECK(l.ret.paired);
  CHECK(l.seeds == 3);
  CHECK(l.ref_seeds == 5);
  // the reference side is its values on seeds 0-2: mean 0.2 normalised; the campaign's 7/30
  CHECK(l.ret.ref == doctest::Approx(0.2));
  CHECK(l.ret.cur == doctest::Approx(7.0 / 30));
  // differences 0.05, 0, 0.05: mean 1/30, sample variance (2 (1/60)^2 + (1/30)^2) / 2 = 1/1200,
  // se = sqrt(1/1200 / 3) = 1/60, df 2
  CHECK(l.ret.diff == doctest::Approx(1.0 / 30));
  CHECK(l.ret.se == doctest::Approx(1.0 / 60));
  CHECK(l.ret.df == doctest::Approx(2));
  // the power with 3 seeds: unpaired from the reference's spread (variance 2.5 / 100 per seed),
  // se0^2 = 0.025 (1/3 + 1/5), Welch df (a^2/2 + b^2/4)^-1 (a+b)^2
  const double a = 0.025 / 3, b = 0.025 / 5, se0 = std::sqrt(a + b), df0 = (a + b) * (a + b) / (a * a / 2 + b * b / 4);
  const double level = 0.05 / 4;  // 2 algorithms in the reference: ppo and x
  CHECK(l.ret.mde == doctest::Approx((t_quantile(1 - level, df0) + t_quantile(0.8, df0)) * se0));
  // a campaign seed the reference lacks: unpaired, all seeds as they are
  auto other = side({1.5, 2.0, 3.5, 4, 5, 6});
  const RegressLine u = line_of(regress(other, ref, opts(0, 0)), "x");
  CHECK_FALSE(u.ret.paired);
  CHECK(u.ret.ref == doctest::Approx(0.3));
}

TEST_CASE("regress: Holm's family-wise false-alarm rate on unchanged code is at most 5 %") {
  // 400 pairs of campaigns of the unchanged algorithms (m = 4 comparisons), tolerance 0 (the bare
  // test): the share with any alarm is the family-wise false-alarm rate; the t tests are exact
  // for normal scores, so it is near but under 5 % (binomial sd 1.1 %); half of the pairs
  // share their seeds (paired), half do not (Welch)
  int alarms = 0, alarms_paired = 0;
  const int runs = 400;
  for (int k = 0; k < runs; ++k) {
    const bool paired = k % 2 == 0;
    const bool a = regress(campaign(100 + k, 8, 2, paired ? 0 : 100), campaign(1000 + k, 8, 2), opts(0, 0)).failed;
    alarms += a;
    alarms_paired += a && paired;
  }
  MESSAGE("family-wise false alarms: " << alarms << " of " << runs << " (" << alarms_paired << " of them paired)");
  CHECK(alarms <= int(0.08 * runs));
  CHECK(alarms >= int(0.01 * runs));  // a test that never alarms has no power either
}

TEST_CASE("paths: names are identifiers, composed paths stay inside their folder, script words are quoted") {
  CHECK(is_identifier("quick", 64));
  CHECK(is_identifier("a.b-c_9", 64));
  CHECK_FALSE(is_identifier("", 64));
  CHECK_FALSE(is_identifier(".hidden", 64));
  CHECK_FALSE(is_identifier("a/b", 64));
  CHECK_FALSE(is_identifier("../x", 64));
  CHECK_FALSE(is_identifier(std::string(65, 'a'), 64));
  CHECK(is_identifier(std::string(64, 'a'), 64));
  CHECK_FALSE(is_identifier("gpu,cpu", 64));
  CHECK(is_identifier("gpu,cpu", 64, ","));
  CHECK(inside("/r/out", "b", "x") == std::filesystem::path("/r/out/b"));
  CHECK(inside("/r/out/", "b/./c", "x") == std::filesystem::path("/r/out/b/c"));
  CHECK(inside("/r/out", "b/../c", "x") == std::filesystem::path("/r/out/c"));
  for (const char* bad : {"../x", "b/../../x", "/etc/passwd", ".", "b/..", ""})
    CHECK_THROWS_AS(inside("/r/out", bad, "the trial folder"), UsageError);
  CHECK_THROWS_WITH(inside("/r/out", "../x", "the trial folder"), doctest::Contains("leads outside /r/out"));
  CHECK(shell_word("/a b/c", "x") == "'/a b/c'");
  CHECK_THROWS_AS(shell_word("a'b", "x"), UsageError);
  CHECK_THROWS_AS(shell_word("a\nb", "x"), UsageError);
  CHECK_THROWS_AS(shell_word(std::string("a\0b", 3), "x"), UsageError);
}

TEST_CASE("paradox statistics: seed means and sds, Welch's standard error and df, by hand") {
  CHECK(mean_of({1, 2, 6}) == 3);
  CHECK(seed_sd({1, 2, 6}, 3) == doctest::Approx(std::sqrt(7.0)));  // (4 + 1 + 9) / 2
  CHECK(std::isnan(seed_sd({5}, 5)));
  // a: mean 10, sd 2, n 4; b: mean 7, sd 1, n 3 → se² = 4/4 + 1/3, df = (4/3)² / (1/3 + (1/9)/2)
  const Spread s = spread(10, 2, 4, 7, 1, 3);
  CHECK(s.diff == 3);
  CHECK(s.se == doctest::Approx(std::sqrt(4.0 / 3)));
  CHECK(s.z == doctest::Approx(3 / std::sqrt(4.0 / 3)));
  CHECK(s.df == doctest::Approx((16.0 / 9) / (1.0 / 3 + 1.0 / 18)));
  CHECK(s.text().find("beyond 2 standard errors") != std::string::npos);
  CHECK(std::isnan(spread(1, 0, 1, 2, 1, 3).se));
  CHECK(spread(1, 0, 1, 2, 1, 3).text() == "no seed spread (one seed on a side)");
  // the last-10 % mean of a column; NaN when a row lacks it
  std::vector<EvalRecord> rows(20);
  for (int i = 0; i < 20; ++i) rows[size_t(i)].metrics["Metrics/Speed"] = i;
  CHECK(tail_mean(rows, "Metrics/Speed") == doctest::Approx(18.5));  // rows 18 and 19
  rows[3].metrics.erase("Metrics/Speed");
  CHECK(std::isnan(tail_mean(rows, "Metrics/Speed")));
}

TEST_CASE("regress: the minimum detectable effect is the shift flagged 80 % of the time (checked by simulation)") {
  // by hand: x's cost on e1 and e2 has sd 0.3 around 2 over 10 seeds, ppo's cost 5; normalised
  // variance of the aggregate's difference (1/4) sum_e 2 s_e^2 / (10 * 25); m = 4 comparisons,
  // Holm's first level 0.05/4; df by Welch-Satterthwaite over the four equal-n components
  const auto ref = campaign(1, 8, 2);
  const RegressResult self = regress(ref, ref, opts(0.1, 0.1));
  const RegressLine& x = line_of(self, "x");
  const Cells c = cells_of(ref);
  double v = 0, den = 0;
  for (const char* e : {"e1", "e2"}) {
    const Cell& k = c.at({"x", e});
    double m = 0, ss = 0;
    for (double y : k.costs) m += y / 10;
    for (double y : k.costs) ss += (y - m) * (y - m);
    const double a = ss / 9 / (10 * c.at({"ppo", e}).cost * c.at({"ppo", e}).cost) / 4;
    v += 2 * a;
    den += 2 * a * a / 9;
  }
  const double df = v * v / den;
  CHECK(x.cost.mde == doctest::Approx(0.1 + (t_quantile(1 - 0.0125, df) + t_quantile(0.8, df)) * std::sqrt(v)));
  // simulation: the MDE of the true spread (sd 0.3, ppo's cost 5: normalised variance per side
  // 2 * 0.09 / (10 * 25) / 4, df 36), fresh reference and campaign pairs on disjoint seeds, the
  // campaign's x cost raised by it (times ppo's cost 5 in raw units): flagged near 80 % of the
  // time, and almost never unshifted
  const double v_true = 2 * (2 * 0.09 / (10 * 25.0)) / 4;
  const double mde_true = 0.1 + (t_quantile(1 - 0.0125, 36) + t_quantile(0.8, 36)) * std::sqrt(v_true);
  const double shift = mde_true * 5;
  int flagged = 0, alarms = 0;
  const int reps = 300;
  for (int k = 0; k < reps; ++k) {
    const auto r = campaign(1000 + 2 * uint64_t(k), 8, 2);
    const auto up = campaign(1001 + 2 * uint64_t(k), 8, 2 + shift, 100);
    const auto same = campaign(1001 + 2 * uint64_t(k), 8, 2, 100);
    flagged += line_of(regress(up, r, opts(0.1, 0.1)), "x").cost.flagged;
    alarms += line_of(regress(same, r, opts(0.1, 0.1)), "x").cost.flagged;
  }
  MESSAGE("shifted by the MDE " << mde_true << ": flagged " << flagged << " of " << reps << "; unshifted: " << alarms);
  CHECK(flagged >= int(0.70 * reps));
  CHECK(flagged <= int(0.90 * reps));
  CHECK(alarms <= int(0.02 * reps));
}

namespace {
// a campaign for the paired design: per seed s a true value mu_s shared by every run of that seed
// (the seed's initial networks, warm-up data, layouts), and per run its own noise sd_run; ppo's
// cost fixed at 5 (the yardstick), x's cost mu_s + shift + sd_run * noise
std::vector<TrialScore> paired_run(const std::vector<double>& mu, uint64_t stream, double sd_run, double shift) {
  fdpi::sim::Rng r(stream);
  std::vector<TrialScore> v;
  for (const char* env : {"e1", "e2"})
    for (size_t s = 0; s < mu.size() / 2; ++s) {
      const double m = mu[(env[1] == '1' ? 0 : mu.size() / 2) + s];
      TrialScore p;
      p.algo = "ppo", p.env = env, p.seed = s, p.ret = 10, p.cost = 5;
      v.push_back(p);
      TrialScore x;
      x.algo = "x", x.env = env, x.seed = s, x.ret = 8, x.cost = m + shift + sd_run * r.normal();
      v.push_back(x);
    }
  return v;
}
std::vector<double> seed_means(uint64_t stream, int n, double sd_seed) {
  fdpi::sim::Rng r(stream);
  std::vector<double> mu;
  for (int i = 0; i < 2 * n; ++i) mu.push_back(2 + sd_seed * r.normal());
  return mu;
}
}  // namespace

TEST_CASE("regress: the paired MDE from a replicate, by hand and by simulation") {
  // by hand: the replicate minus the reference per seed, d_e, normalised by ppo's cost 5; the
  // aggregate over E = 2 envs: vp = sum_e var(d_e) / n / (25 E^2), df by Welch-Satterthwaite
  // with n - 1 per cell; m = 4 comparisons, Holm's first level 0.05 / 4, cost one-sided
  const auto mu = seed_means(3, 10, 0.3);
  const auto ref = paired_run(mu, 11, 0.1, 0), rep = paired_run(mu, 12, 0.1, 0);
  double vp = 0, den = 0;
  for (const char* e : {"e1", "e2"}) {
    std::vector<double> d;
    for (const auto& a : rep)
      for (const auto& b : ref)
        if (a.algo == "x" && b.algo == "x" && a.env == e && b.env == e && a.seed == b.seed) d.push_back((a.cost - b.cost) / 5);
    double m = 0, ss = 0;
    for (double y : d) m += y / double(d.size());
    for (double y : d) ss += (y - m) * (y - m);
    const double a = ss / 9 / 10 / 4;
    vp += a;
    den += a * a / 9;
  }
  const double dfp = vp * vp / den;
  const RegressResult self = regress(ref, ref, opts(0, 0), rep);
  const RegressLine& x = line_of(self, "x");
  CHECK(x.cost.mde_paired == doctest::Approx((t_quantile(1 - 0.0125, dfp) + t_quantile(0.8, dfp)) * std::sqrt(vp)));
  // seeds that share most of their spread: the paired MDE is far below the unpaired one
  CHECK(x.cost.mde_paired < 0.6 * x.cost.mde);
  // no replicate, or one without the reference's seeds: no paired figure
  CHECK(std::isnan(line_of(regress(ref, ref, opts(0, 0)), "x").cost.mde_paired));
  auto other = rep;
  for (auto& s : other) s.seed += 100;
  CHECK(std::isnan(line_of(regress(ref, ref, opts(0, 0), other), "x").cost.mde_paired));
  // a replicate with the reference's bits on every seed of a cell measures no spread: no paired
  // figure there (not a zero MDE); the other algorithm keeps its own
  auto same = rep;
  for (auto& s : same)
    if (s.algo == "x" && s.env == std::string("e2"))
      for (const auto& b : ref)
        if (b.algo == "x" && b.env == s.env && b.seed == s.seed) s.cost = b.cost;
  CHECK(std::isnan(line_of(regress(ref, ref, opts(0, 0), same), "x").cost.mde_paired));
  CHECK(std::isnan(line_of(regress(ref, ref, opts(0, 0), rep), "ppo").cost.mde_paired));

  // simulation: the true paired MDE (run noise 0.1 on both sides: var of a difference 2 * 0.01,
  // normalised by 25, 10 seeds a cell, E = 2: vp = 2 * (0.02 / 25) / 10 / 4, df 18), fresh seeds
  // and runs each time, the campaign's x cost raised by it (times 5 in raw units): flagged near
  // 80 % of the time by the paired test, almost never unshifted
  const double vp_true = 2 * (0.02 / 25) / 10 / 4;
  const double mde_true = (t_quantile(1 - 0.0125, 18) + t_quantile(0.8, 18)) * std::sqrt(vp_true);
  int flagged = 0, alarms = 0, near = 0;
  const int reps = 300;
  for (int k = 0; k < reps; ++k) {
    const auto m = seed_means(5000 + uint64_t(k), 10, 0.3);
    const auto r = paired_run(m, 20000 + 3 * uint64_t(k), 0.1, 0);
    const auto rp = paired_run(m, 20001 + 3 * uint64_t(k), 0.1, 0);
    const auto up = paired_run(m, 20002 + 3 * uint64_t(k), 0.1, mde_true * 5);
    const auto same = paired_run(m, 20002 + 3 * uint64_t(k), 0.1, 0);
    const RegressLine f = line_of(regress(up, r, opts(0, 0), rp), "x");
    CHECK(f.cost.paired);
    flagged += f.cost.flagged;
    alarms += line_of(regress(same, r, opts(0, 0), rp), "x").cost.flagged;
    // the estimate from one replicate is near the truth most of the time
    near += std::abs(f.cost.mde_paired / mde_true - 1) < 0.35;
  }
  MESSAGE("paired, shifted by the MDE " << mde_true << ": flagged " << flagged << " of " << reps << "; unshifted: "
                                        << alarms << "; estimates within 35 %: " << near);
  CHECK(flagged >= int(0.70 * reps));
  CHECK(flagged <= int(0.90 * reps));
  CHECK(alarms <= int(0.03 * reps));
  CHECK(near >= int(0.80 * reps));
}
