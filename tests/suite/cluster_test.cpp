// Scale-out: the shard partition (every trial owned exactly once, balanced by estimated cost,
// the same for every caller), --shard and Slurm's array variables parsed or refused, and the
// merge of stores (duplicates with equal results are one trial; a finished copy supersedes an
// unfinished one; different results are a conflict and leave the target untouched).
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "suite/cluster/merge.hpp"
#include "suite/cluster/shard.hpp"

using namespace fdpi::suite;
namespace fs = std::filesystem;

namespace {
Campaign grid() {
  return parse_campaign(R"(
name = "t"
algos = ["ppo", "sac-fdpi", "sac-lag", "fcsrl"]
envs = ["SafetyPointGoal1-v0", "SafetyHopperVelocity-v1"]
seeds = 5
steps = 20000
[algo.sac-fdpi]
steps = 200000
)",
                        "t.toml");
}

fs::path temp_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string("fdpi-cluster-test-") + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TrialRecord trial(const std::string& id, const std::string& status) {
  TrialRecord t;
  t.id = id;
  t.campaign = std::string("t");
  t.algo = std::string("ppo");
  t.env = std::string("SafetyPointGoal1-v0");
  t.status = status;
  t.folder = id;
  return t;
}
std::vector<EvalRecord> rows(int n, double ret, double wall) {
  std::vector<EvalRecord> v;
  for (int i = 0; i < n; ++i) {
    EvalRecord r;
    r.row = i, r.steps = 1000 * (i + 1), r.ep_ret = ret + i, r.ep_cost = 2;
    r.metrics = {{"TotalEnvSteps", double(r.steps)}, {"Metrics/EpRet", r.ep_ret}, {"Time/Total", wall * (i + 1)}};
    v.push_back(r);
  }
  return v;
}
}  // namespace

TEST_CASE("shards: every trial exactly once, balanced by cost, deterministic") {
  const Campaign c = grid();
  const double total = std::accumulate(c.trials.begin(), c.trials.end(), 0.0,
                                       [](double s, const TrialSpec& t) { return s + trial_core_seconds(t); });
  double biggest = 0;
  for (const auto& t : c.trials) biggest = std::max(biggest, trial_core_seconds(t));
  for (int n : {1, 2, 3, 4, 7, 40, 100}) {
    const auto owner = assign_shards(c.trials, n);
    REQUIRE(owner.size() == c.trials.size());
    std::vector<double> load(size_t(n), 0.0);
    for (size_t i = 0; i < owner.size(); ++i) {
      REQUIRE(owner[i] >= 0);
      REQUIRE(owner[i] < n);
      load[size_t(owner[i])] += trial_core_seconds(c.trials[i]);
    }
    // the greedy bound: no shard exceeds the mean load by more than the largest trial
    const double mx = *std::max_element(load.begin(), load.end());
    CHECK(mx <= total / n + biggest + 1e-9);
    CHECK(assign_shards(c.trials, n) == owner);  // the same answer for every shard's process
  }
  // the 10 SAC-FDPI trials (200k steps) dominate: with 10 shards each gets one of them
  const auto owner = assign_shards(c.trials, 10);
  std::vector<int> fdpi_per_shard(10, 0);
  for (size_t i = 0; i < c.trials.size(); ++i)
    if (c.trials[i].algo == "sac-fdpi") ++fdpi_per_shard[size_t(owner[i])];
  CHECK(std::all_of(fdpi_per_shard.begin(), fdpi_per_shard.end(), [](int k) { return k == 1; }));
}

TEST_CASE("shards: --shard I/N and the Slurm array variables") {
  CHECK(parse_shard("0/1").index == 0);
  CHECK(parse_shard("3/4").count == 4);
  CHECK(parse_shard("3/4").label() == "3-of-4");
  CHECK_THROWS_AS(parse_shard("4/4"), UsageError);
  CHECK_THROWS_AS(parse_shard("1"), UsageError);
  CHECK_THROWS_AS(parse_shard("-1/4"), UsageError);
  CHECK_THROWS_AS(parse_shard("a/b"), UsageError);
  CHECK_THROWS_AS(parse_shard("0/0"), UsageError);
  CHECK(store_file(std::nullopt) == "results.db");
  CHECK(store_file(Shard{2, 5}) == "results.shard-2-of-5.db");

  ::unsetenv("SLURM_ARRAY_TASK_ID");
  CHECK(!shard_from_slurm());
  ::setenv("SLURM_ARRAY_TASK_ID", "6", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "3", 1);  // --array=3-6
  const auto s = shard_from_slurm();
  REQUIRE(s);
  CHECK(s->index == 3);
  CHECK(s->count == 4);
  ::setenv("SLURM_ARRAY_TASK_MIN", "0", 1);  // task 6 of 4 consecutive tasks from 0: an array with a step
  CHECK_THROWS_AS(shard_from_slurm(), UsageError);
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  CHECK_THROWS_AS(shard_from_slurm(), UsageError);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
}

TEST_CASE("merge: duplicates, superseded copies, conflicts") {
  const fs::path d = temp_dir("merge");
  {
    Store a(d / "a.db"), b(d / "b.db");
    a.put_trial(trial("t1", "finished")), a.put_rows("t1", rows(3, 10, 1.0));
    a.put_trial(trial("t2", "interrupted")), a.put_rows("t2", rows(1, 5, 1.0));
    b.put_trial(trial("t1", "finished")), b.put_rows("t1", rows(3, 10, 2.5));  // only the wall clock differs
    b.put_trial(trial("t2", "finished")), b.put_rows("t2", rows(4, 5, 1.0));
    b.put_trial(trial("t3", "finished")), b.put_rows("t3", rows(2, 0, 1.0));
  }
  const MergeResult r = merge_stores({d / "a.db", d / "b.db"}, d / "m.db");
  CHECK(r.stores == 2);
  CHECK(r.trials == 3);
  CHECK(r.duplicates == 1);
  CHECK(r.superseded == 1);
  {
    Store m(d / "m.db");
    const auto ts = m.trials();
    REQUIRE(ts.size() == 3);
    CHECK(ts[1].id == "t2");
    CHECK(ts[1].status == "finished");
    CHECK(m.rows("t2").size() == 4);
  }
  {
    Store c(d / "c.db");
    c.put_trial(trial("t1", "finished")), c.put_rows("t1", rows(3, 10.5, 1.0));  // other results
  }
  const auto before = fs::file_size(d / "m.db");
  try {
    merge_stores({d / "m.db", d / "c.db"}, d / "m.db");
    FAIL("no conflict");
  } catch (const MergeConflict& e) {
    const std::string w = e.what();
    CHECK(w.find("t1") != std::string::npos);
    CHECK(w.find("m.db") != std::string::npos);
    CHECK(w.find("c.db") != std::string::npos);
    CHECK(w.find("Metrics/EpRet 10 against 10.5") != std::string::npos);
  }
  CHECK(fs::file_size(d / "m.db") == before);
  CHECK(Store(d / "m.db").trials().size() == 3);
  fs::remove_all(d);
}

TEST_CASE("trial cost estimates: within 2x of the trials measured at 64 units, the default width as measured") {
  // the measured means of data/results/ (one trial per core, wall seconds): the ci campaign
  // (64 units, PointCircle1, 100k samples, 10 evaluation episodes every 5000) and the quick one
  // (64 units, PointGoal1, off-policy 30k samples, 3 episodes every 5000; FCSRL 60k)
  const Campaign c = parse_campaign(R"(
name = "t"
algos = ["sac-fdpi", "sac-lag", "ppo", "fcsrl"]
envs = ["SafetyPointCircle1-v0", "SafetyPointGoal1-v0"]
seeds = 1
steps = 100000
[set]
hidden = 64
)", "t.toml");
  auto est = [&](const char* algo, const char* env, long steps) {
    for (TrialSpec t : c.trials)
      if (t.algo == algo && t.env == env) {
        t.steps = steps;
        return trial_core_seconds(t);
      }
    FAIL("no trial");
    return 0.0;
  };
  struct Measured { const char* algo; const char* env; long steps; double lo, hi; };
  for (const Measured& m : {Measured{"sac-fdpi", "SafetyPointCircle1-v0", 100000, 175.5, 183.6},
                            Measured{"sac-lag", "SafetyPointCircle1-v0", 100000, 77.7, 133.4},
                            Measured{"sac-fdpi", "SafetyPointGoal1-v0", 30000, 55.4, 55.4},
                            Measured{"sac-lag", "SafetyPointGoal1-v0", 30000, 24.9, 24.9},
                            Measured{"fcsrl", "SafetyPointGoal1-v0", 60000, 6.0, 6.2},
                            Measured{"ppo", "SafetyPointCircle1-v0", 100000, 8.9, 18.6}}) {
    CAPTURE(m.algo);
    CAPTURE(m.env);
    const double e = est(m.algo, m.env, m.steps);
    CAPTURE(e);
    CHECK(e >= 0.5 * m.lo);
    CHECK(e <= 2.0 * m.hi);
  }
  // at the default width (256) on PointGoal1, one SAC-FDPI trial per core ran 92 samples/s
  const Campaign d = parse_campaign(R"(
name = "d"
algos = ["sac-fdpi"]
envs = ["SafetyPointGoal1-v0"]
seeds = 1
steps = 920000
)", "d.toml");
  CHECK(trial_core_seconds(d.trials[0]) == doctest::Approx(10000.0).epsilon(1e-9));
}
