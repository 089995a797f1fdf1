// Durable trials in process: every algorithm of every trainer family is stopped at safe
// points, its state written through the TrialStore (checkpoint + replay log) and the
// objects destroyed; fresh objects load the checkpoint and continue. The rows (all but the
// wall-clock columns) and the final parameters must equal those of an uninterrupted run,
// bit for bit. Also: the archive's refusals, the checkpoint rotation and the damaged-file
// fallback, and the replay log's compaction when the ring wraps.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <zlib.h>

#include "rl/algo/registry.hpp"
#include "rl/train/checkpoint.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"
#include "rl/train/on_policy.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"

using namespace fdpi::rl;
namespace fs = std::filesystem;
using fdpi::sim::StateIO;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("fdpi_resume_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// one row as the exact values a progress.csv row holds, wall-clock columns left out
using Row = std::vector<double>;
Row row_of(const EvalRow& r) {
  Row v = {double(r.steps), double(r.updates), r.ep_ret,        r.ep_cost,     r.ep_len,
           r.train_ret,     r.train_cost,      r.feasible_ratio, r.dual_active, r.violation_share};
  for (const auto& [k, x] : r.metrics) v.push_back(x);
  return v;
}
Row row_of(const EpochRow& r) {
  Row v = {double(r.steps), double(r.epoch), r.ep_ret, r.ep_cost, r.ep_len, double(r.episodes), r.value_r, r.value_c};
  for (const auto& [k, x] : r.metrics) v.push_back(x);
  return v;
}
bool same(const Row& a, const Row& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i]) && !(std::isnan(a[i]) && std::isnan(b[i]))) return false;
  return true;
}

using Params = std::vector<std::vector<float>>;
template <typename A>
Params params_of(A& a) {
  Params p;
  for (auto& [name, v] : a.parameters()) p.emplace_back(v->begin(), v->end());
  return p;
}

// A trial of `algo` run in segments: each segment builds fresh learner and trainer
// objects, loads the store's checkpoint (after the first), runs until the next stop point
// (a safe-point count) and writes a checkpoint there. No stops: one uninterrupted run.
struct Result {
  std::vector<Row> rows;
  Params params;
  int safe_points = 0;
};

// between(k) runs after segment k stopped, before the next one loads (to damage the folder)
Result run_segments(const std::string& algo, const std::string& env, const Settings& s, std::vector<int> stops,
                    const fs::path& dir, const std::function<void(size_t)>& between = {}) {
  Result res;
  const auto& spec = fdpi::sim::find_env(env)->spec;
  TrialStore store(dir);
  int seen = 0;  // safe points over all segments
  for (size_t seg = 0; seg <= stops.size(); ++seg) {
    const int stop_at = seg < stops.size() ? stops[seg] : -1;
    auto load = [&](Trainer& t) {
      if (seg == 0) return;
      std::string note;
      auto payload = store.load(note);
      REQUIRE(payload);
      StateIO r(*payload);
      store.read_position(r);
      int seen_saved = 0;
      r.val("seen", seen_saved);
      t.persist(r);
      if (RecordRing* ring = t.replay()) store.restore_ring(*ring, t.resimulator());
      REQUIRE(r.at_end());
      seen = seen_saved;
    };
    bool stopped = false;
    auto pause = [&](Trainer& t) {
      return [&, stop_at](bool) {
        ++seen;
        if (seen != stop_at) return false;
        store.save(t.replay(), [&](StateIO& w) {
          w.val("seen", seen);
          t.persist(w);
        });
        stopped = true;
        return true;
      };
    };
    bool done = false;
    if (is_on_policy(algo)) {
      auto a = make_on_policy_algorithm(algo, spec.obs_dim, spec.act_dim, s, 5);
      OnPolicyTrainer t(env, *a, s, 9);
      load(t);
      done = t.run([&](const EpochRow& r) { res.rows.push_back(row_of(r)); }, pause(t));
      res.params = params_of(*a);
    } else if (is_fcsrl(algo)) {
      auto a = make_fcsrl(spec.obs_dim, spec.act_dim, s, 5);
      FcsrlTrainer t(env, *a, s, 9);
      load(t);
      done = t.run([&](const EvalRow& r) { res.rows.push_back(row_of(r)); }, nullptr, pause(t));
      res.params = params_of(*a);
    } else {
      auto a = make_algorithm(algo, spec.obs_dim, spec.act_dim, s, 5);
      OffPolicyTrainer t(env, *a, s, 9);
      load(t);
      done = t.run([&](const EvalRow& r) { res.rows.push_back(row_of(r)); }, nullptr, pause(t));
      res.params = params_of(*a);
    }
    CHECK(done == !stopped);
    if (done) break;
    if (between) between(seg);
  }
  res.safe_points = seen;
  return res;
}

Settings small(const std::string& algo) {
  Settings s = trial_settings(algo);
  if (is_on_policy(algo)) {
    s.set("steps=4000", algo);
    s.set("steps_per_epoch=1000", algo);
    s.set("hidden=16", algo);
    s.set("update_iters=2", algo);
  } else if (is_fcsrl(algo)) {
    s.set("steps=3000", algo);
    s.set("hidden=16", algo);
    s.set("z_dim=8", algo);
    s.set("batch=16", algo);
    s.set("buckets=15", algo);
    s.set("num_envs=4", algo);
    s.set("warmup_episodes=2", algo);
    s.set("collect_per_step=8", algo);
    s.set("eval_every=1000", algo);
    s.set("eval_episodes=1", algo);
  } else {
    s.set("steps=1000", algo);
    s.set("hidden=16", algo);
    s.set("batch=32", algo);
    s.set("warmup=200", algo);
    s.set("eval_every=300", algo);
    s.set("eval_episodes=1", algo);
    s.set("buffer=300", algo);  // smaller than the trial: the ring wraps between checkpoints
    s.set("dual_threshold=-1", algo);  // FDPI's dual sampler (and IS weights) from the first update
    s.set("fea_window=50", algo);
  }
  return s;
}

void check_resume(const std::string& algo, const std::string& env, const Settings& s, std::vector<int> stops,
                  const std::function<void(size_t, const fs::path&)>& between = {}) {
  CAPTURE(algo);
  CAPTURE(env);
  const fs::path full_dir = fresh_dir(algo + "_full");
  const Result full = run_segments(algo, env, s, {}, full_dir);
  fs::remove_all(full_dir);
  REQUIRE(full.safe_points > stops.back());
  const fs::path dir = fresh_dir(algo + "_seg");
  std::function<void(size_t)> hook;
  if (between) hook = [&](size_t k) { between(k, dir); };
  const Result seg = run_segments(algo, env, s, stops, dir, hook);
  REQUIRE(full.rows.size() == seg.rows.size());
  REQUIRE(!full.rows.empty());
  for (size_t i = 0; i < full.rows.size(); ++i) {
    CAPTURE(i);
    CHECK(same(full.rows[i], seg.rows[i]));
  }
  CHECK(full.params == seg.params);
  fs::remove_all(dir);
}

}  // namespace

TEST_CASE("every off-policy algorithm resumes bit-identically (navigation env, ring wrapping)") {
  for (const auto& a : algorithms()) {
    if (is_on_policy(a.id) || is_fcsrl(a.id)) continue;
    // stops inside the warm-up, between evaluations, and right after one
    check_resume(a.id, "SafetyPointGoal1-v0", small(a.id), {37, 151, 250, 330});
  }
}

namespace {
// the folder as moved without its replay logs: only checkpoints and replay.actions remain
void drop_replay_logs(const fs::path& dir) {
  int dropped = 0;
  for (auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".log" && e.path().filename().string().rfind("replay.", 0) == 0) {
      fs::remove(e.path());
      ++dropped;
    }
  REQUIRE(dropped > 0);
  REQUIRE(fs::exists(dir / "replay.actions"));
}
}  // namespace

TEST_CASE("an off-policy trial moved without its replay log resumes bit-identically (replay re-simulated)") {
  // every other stop drops the logs, so the resumed segments also rebuild from a log
  // generation that a rebuild wrote; the ring (300) wraps, so the rebuild re-simulates
  // writes that are no longer in it
  auto drop_some = [](size_t k, const fs::path& dir) {
    if (k % 2 == 0) drop_replay_logs(dir);
  };
  for (const char* algo : {"sac-fdpi", "sac-lag", "dsac-t-pen"})
    check_resume(algo, "SafetyPointGoal1-v0", small(algo), {37, 151, 250, 330}, drop_some);
  Settings s = small("sac");
  s.set("steps=600", "sac");
  s.set("eval_every=600", "sac");
  check_resume("sac", "SafetyAntVelocity-v1", s, {61, 160, 233}, drop_some);
}

TEST_CASE("a re-simulation that does not give back the replay is refused") {
  const Settings s = small("sac-fdpi");
  const fs::path dir = fresh_dir("resim_refused");
  // stop at 37, then change one action in replay.actions (with its chunk's own CRC
  // rewritten, so only the check against the original records can notice): the next
  // segment's load must refuse
  auto tamper = [&](size_t) {
    drop_replay_logs(dir);
    std::fstream f(dir / "replay.actions", std::ios::binary | std::ios::in | std::ios::out);
    char h[36];
    f.read(h, 36);
    uint64_t n = 0;
    uint32_t cb = 0;
    std::memcpy(&n, h + 12, 8);
    std::memcpy(&cb, h + 20, 4);
    REQUIRE(cb == 2 * 4 + 2 * 4 + 1);  // u (2), L_p, L_d, the dual flag
    std::vector<char> data(n * cb);
    f.read(data.data(), std::streamsize(data.size()));
    float u0 = 0;
    std::memcpy(&u0, data.data() + 5 * cb, 4);
    u0 = u0 > 0 ? u0 - 0.25f : u0 + 0.25f;
    std::memcpy(data.data() + 5 * cb, &u0, 4);
    const uint32_t c = uint32_t(crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(data.data()), uInt(data.size())));
    f.seekp(28);
    f.write(reinterpret_cast<const char*>(&c), 4);
    f.seekp(36);
    f.write(data.data(), std::streamsize(data.size()));
  };
  CHECK_THROWS_WITH_AS(run_segments("sac-fdpi", "SafetyPointGoal1-v0", s, {37}, dir, tamper),
                       doctest::Contains("does not give back the replay's writes 0 to"), fdpi::sim::StateError);
  fs::remove_all(dir);
}

TEST_CASE("SAC resumes bit-identically on every locomotion robot (ODE state rebuilt by replay)") {
  for (const char* env : {"SafetyHopperVelocity-v1", "SafetyHalfCheetahVelocity-v1", "SafetySwimmerVelocity-v1",
                          "SafetyWalker2dVelocity-v1", "SafetyAntVelocity-v1", "SafetyHumanoidVelocity-v1"}) {
    Settings s = small("sac");
    s.set("steps=600", "sac");
    s.set("eval_every=600", "sac");
    check_resume("sac", env, s, {61, 160, 233});
  }
}

TEST_CASE("every on-policy algorithm resumes bit-identically between epochs") {
  for (const auto& a : algorithms()) {
    if (!is_on_policy(a.id)) continue;
    check_resume(a.id, "SafetyPointCircle1-v0", small(a.id), {1, 2});
  }
}

TEST_CASE("an on-policy trial with a stat_window resumes bit-identically (the window crosses the resume)") {
  // 2 episodes of PointCircle1 per epoch, a window of 3: every J_C after the first epoch mixes two
  // epochs, so a window lost at the resume moves the multiplier
  Settings s = small("ppo-lag");
  s.set("stat_window=3", "ppo-lag");
  check_resume("ppo-lag", "SafetyPointCircle1-v0", s, {1, 2});
}

TEST_CASE("FCSRL resumes bit-identically (warm-up, collection and gradient phases, pending episodes)") {
  check_resume("fcsrl", "SafetyPointCircle1-v0", small("fcsrl"), {20, 90, 151, 200});
}

TEST_CASE("StateIO refuses a mismatched or truncated checkpoint, naming the item") {
  StateIO w;
  int a = 3;
  std::vector<float> v = {1, 2, 3};
  w.val("a", a);
  w.vec("v", v);
  {
    StateIO r(w.bytes());
    int b = 0;
    std::vector<float> u(3);
    r.val("a", b);
    r.vec("v", u);
    CHECK(b == 3);
    CHECK(u == v);
    CHECK(r.at_end());
  }
  {
    StateIO r(w.bytes());
    double b = 0;
    CHECK_THROWS_WITH_AS(r.val("a", b), doctest::Contains("'a' holds 4 bytes where 8 are expected"),
                         fdpi::sim::StateError);
  }
  {
    StateIO r(w.bytes());
    int b = 0;
    CHECK_THROWS_WITH_AS(r.val("b", b), doctest::Contains("'a' found where 'b' is expected"), fdpi::sim::StateError);
  }
  {
    const std::string cut = w.bytes().substr(0, w.bytes().size() - 2);
    StateIO r(cut);
    int b = 0;
    std::vector<float> u(3);
    r.val("a", b);
    CHECK_THROWS_WITH_AS(r.vec("v", u), doctest::Contains("truncated"), fdpi::sim::StateError);
  }
  {
    StateIO r(w.bytes());
    int b = 0;
    std::vector<float> u(2);  // a network of another size
    r.val("a", b);
    CHECK_THROWS_AS(r.vec("v", u), fdpi::sim::StateError);
  }
}

namespace {
// a ring of 4-byte records holding their write index
struct CountingRing final : RecordRing {
  size_t cap;
  uint64_t n = 0;
  std::vector<uint32_t> slots;
  explicit CountingRing(size_t c) : cap(c), slots(c, 0) {}
  void add() {
    slots[n % cap] = uint32_t(n + 1);
    ++n;
  }
  size_t capacity() const override { return cap; }
  uint64_t written() const override { return n; }
  size_t record_bytes() const override { return 4; }
  void pack(size_t s, char* out) const override { std::memcpy(out, &slots[s], 4); }
  void unpack(size_t s, const char* in) override { std::memcpy(&slots[s], in, 4); }
};
uint64_t restore(const fs::path& dir, CountingRing& ring, std::string* note = nullptr, const Resimulator& resim = {},
                 std::string* restore_note = nullptr) {
  TrialStore store(dir);
  std::string msg;
  auto p = store.load(msg);
  if (note) *note = msg;
  REQUIRE(p);
  StateIO r(*p);
  store.read_position(r);
  r.val("n", ring.n);
  store.restore_ring(ring, resim);
  if (restore_note) *restore_note = store.restore_note();
  return ring.n;
}
// ... whose compact form (when `compact`) is the record's low byte, from which the
// "simulation" gives back the record: write g holds g + 1
struct CompactCountingRing final : RecordRing {
  CountingRing r;
  bool compact = true;
  explicit CompactCountingRing(size_t c) : r(c) {}
  size_t capacity() const override { return r.cap; }
  uint64_t written() const override { return r.n; }
  size_t record_bytes() const override { return 4; }
  void pack(size_t s, char* out) const override { r.pack(s, out); }
  void unpack(size_t s, const char* in) override { r.unpack(s, in); }
  size_t compact_bytes() const override { return compact ? 1 : 0; }
  void pack_compact(size_t s, char* out) const override { *out = char(r.slots[s] & 0xff); }
};
// a process reopening the folder: the store with its checkpoint's position read, the
// ring's write count set (the ring's records are left to restore_ring)
std::unique_ptr<TrialStore> reopen(const fs::path& dir, uint64_t& n) {
  auto store = std::make_unique<TrialStore>(dir);
  std::string note;
  auto p = store->load(note);
  REQUIRE(p);
  StateIO in(*p);
  store->read_position(in);
  in.val("n", n);
  return store;
}
Resimulator counting_resim(uint32_t offset) {
  return [offset](uint64_t n, const char* compact, const std::function<void(uint64_t, const char*)>& out) {
    for (uint64_t g = 0; g < n; ++g) {
      CHECK(uint8_t(compact[g]) == uint8_t(g + 1));
      const uint32_t v = uint32_t(g + offset);
      out(g, reinterpret_cast<const char*>(&v));
    }
  };
}
}  // namespace

TEST_CASE("TrialStore: the actions log, started late, rebuilds a missing or damaged replay log") {
  const fs::path dir = fresh_dir("actions");
  CompactCountingRing ring(50);
  auto save = [&] {
    TrialStore store(dir);
    std::string note;
    if (auto p = store.load(note)) {  // a process per checkpoint, as a resumed trial
      StateIO r(*p);
      store.read_position(r);
      uint64_t n = 0;
      r.val("n", n);
      CompactCountingRing tmp(50);
      tmp.r.n = n;
      tmp.compact = ring.compact;
      store.restore_ring(tmp);
    }
    store.save(&ring, [&](StateIO& w) { w.val("n", ring.r.n); });
    return store.stats();
  };
  // a trial from before the actions log: none is written
  ring.compact = false;
  for (int i = 0; i < 7; ++i) ring.r.add();
  save();
  CHECK(!fs::exists(dir / "replay.actions"));
  ring.compact = true;
  {
    // a resume that started the actions log and stopped before its first checkpoint: the
    // checkpoint does not know the log, which still rebuilds the replay
    const fs::path moved = fresh_dir("actions_moved");
    {
      CompactCountingRing r(50);
      CHECK(restore(dir, r.r) == 7);  // (a plain ring: only to read the count)
      CompactCountingRing c(50);
      auto store = reopen(dir, c.r.n);
      store->restore_ring(c, counting_resim(1));
      CHECK(store->restore_note().find("started") != std::string::npos);
    }
    fs::copy(dir, moved, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    fs::remove(moved / "replay.0.log");
    CompactCountingRing r(50);
    auto store = reopen(moved, r.r.n);
    store->restore_ring(r, counting_resim(1));
    CHECK(store->restore_note().find("rebuilt") != std::string::npos);
    CHECK(r.r.slots == ring.r.slots);
    fs::remove_all(moved);
  }
  // the binary that keeps one resumes it: started from the replay log, then appended to
  for (int i = 0; i < 9; ++i) ring.r.add();
  CHECK(save().actions_bytes == 2 * 36 + 16);  // a chunk of 7 started from the log, one of 9 appended
  for (int i = 0; i < 20; ++i) ring.r.add();
  CHECK(save().actions_bytes == 3 * 36 + 36);
  const std::vector<uint32_t> want = ring.r.slots;
  // without the replay log: rebuilt, and said so
  fs::remove(dir / "replay.0.log");
  {
    CompactCountingRing r(50);
    CountingRing& plain = r.r;
    auto store = reopen(dir, plain.n);
    store->restore_ring(r, counting_resim(1));
    CHECK(plain.slots == want);
    CHECK(store->restore_note().find("rebuilt by re-simulating") != std::string::npos);
    CHECK(store->stats().resimulated == 36);
    // a re-simulation that gives other records is refused, naming the writes
    CompactCountingRing bad(50);
    auto s2 = reopen(dir, bad.r.n);
    CHECK_THROWS_WITH_AS(s2->restore_ring(bad, counting_resim(2)), doctest::Contains("writes 0 to 6"),
                         fdpi::sim::StateError);
    // and with no way to re-simulate, the missing log is the error, as before
    CompactCountingRing none(50);
    auto s3 = reopen(dir, none.r.n);
    CHECK_THROWS_WITH_AS(s3->restore_ring(none), doctest::Contains("holds 0 bytes"), fdpi::sim::StateError);
  }
  // the rebuild wrote a new log generation; a damaged one is rebuilt too
  {
    CompactCountingRing r(50);
    auto store = reopen(dir, r.r.n);
    store->restore_ring(r, counting_resim(1));
    REQUIRE(fs::exists(dir / "replay.1.log"));
    store->save(&r, [&](StateIO& w) { w.val("n", r.r.n); });
  }
  {
    std::fstream f(dir / "replay.1.log", std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(40);
    f.put('\x7f');
  }
  {
    CountingRing plain(50);  // no compact form: the damage is the error
    CHECK_THROWS_WITH_AS(restore(dir, plain), doctest::Contains("checksum mismatch"), fdpi::sim::StateError);
  }
  {
    CompactCountingRing r(50);
    auto store = reopen(dir, r.r.n);
    store->restore_ring(r, counting_resim(1), false);  // read-only: nothing written
    CHECK(r.r.slots == want);
    CHECK(store->restore_note().find("checksum mismatch") != std::string::npos);
    CHECK(!fs::exists(dir / "replay.2.log"));
  }
  // an actions log lost while the replay log is kept: started again from the replay, not
  // appended to across a hole
  {
    fs::remove(dir / "replay.actions");
    std::fstream f(dir / "replay.1.log", std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(40);
    f.put(char(want[3] & 0xff));  // undo the damage above: the log is whole again
  }
  {
    CompactCountingRing r(50);
    auto store = reopen(dir, r.r.n);
    store->restore_ring(r, counting_resim(1));
    CHECK(store->restore_note().find("started") != std::string::npos);
    CHECK(store->restore_note().find("missing or short") != std::string::npos);
    CHECK(r.r.slots == want);
    for (int i = 0; i < 4; ++i) r.r.add();
    store->save(&r, [&](StateIO& w) { w.val("n", r.r.n); });
    CHECK(store->stats().actions_bytes == 36 + 36 + 36 + 4);  // 36 writes again, then 4
  }
  for (auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".log") fs::remove(e.path());
  {
    CompactCountingRing r(50);
    auto store = reopen(dir, r.r.n);
    store->restore_ring(r, counting_resim(1));
    CHECK(store->restore_note().find("rebuilt") != std::string::npos);
    CHECK(r.r.n == 40);
  }
  // a ring that overwrote writes before they were logged can no longer keep the actions log
  {
    const fs::path d2 = fresh_dir("actions_wrap");
    CompactCountingRing r(10);
    TrialStore store(d2);
    for (int i = 0; i < 8; ++i) r.r.add();
    store.save(&r, [&](StateIO& w) { w.val("n", r.r.n); });
    CHECK(fs::exists(d2 / "replay.actions"));
    for (int i = 0; i < 11; ++i) r.r.add();
    store.save(&r, [&](StateIO& w) { w.val("n", r.r.n); });
    CHECK(!fs::exists(d2 / "replay.actions"));
    CHECK(store.stats().actions_bytes == 0);
    fs::remove_all(d2);
  }
  fs::remove_all(dir);
}

TEST_CASE("TrialStore: rotation, damaged newest checkpoint, torn log tail, compaction") {
  const fs::path dir = fresh_dir("store");
  CountingRing ring(10);
  TrialStore store(dir);
  auto save = [&] { store.save(&ring, [&](StateIO& w) { w.val("n", ring.n); }); };
  for (int i = 0; i < 7; ++i) ring.add();
  save();
  CHECK(store.stats().appended == 7);
  for (int i = 0; i < 5; ++i) ring.add();
  save();
  CHECK(store.stats().appended == 5);
  CHECK(fs::exists(dir / "checkpoint.prev.bin"));
  {
    CountingRing r(10);
    CHECK(restore(dir, r) == 12);
    CHECK(r.slots == ring.slots);  // writes 3..12 in slots (g mod 10)
  }
  // a torn tail from an interrupted append is cut away
  {
    std::ofstream f(dir / "replay.0.log", std::ios::binary | std::ios::app);
    f << "RPLC-garbage";
  }
  {
    CountingRing r(10);
    CHECK(restore(dir, r) == 12);
    CHECK(r.slots == ring.slots);
  }
  // the newest checkpoint damaged (truncated): the previous one is used, with a message
  fs::resize_file(dir / "checkpoint.bin", fs::file_size(dir / "checkpoint.bin") - 3);
  {
    CountingRing r(10);
    std::string note;
    CHECK(restore(dir, r, &note) == 7);
    CHECK(note.find("damaged") != std::string::npos);
    CHECK(note.find("previous checkpoint") != std::string::npos);
    for (uint64_t g = 0; g < 7; ++g) CHECK(r.slots[g] == g + 1);
  }
  CHECK(fs::exists(dir / "checkpoint.damaged.bin"));
  // both damaged: refused
  {
    std::ofstream(dir / "checkpoint.prev.bin", std::ios::binary) << "FDPICKP1junk";
    TrialStore s2(dir);
    std::string note;
    CHECK_THROWS_WITH_AS(s2.load(note), doctest::Contains("no usable checkpoint"), fdpi::sim::StateError);
  }
  fs::remove_all(dir);
  // compaction: a trial far longer than the ring keeps the log bounded
  fs::create_directories(dir);
  {
    TrialStore s3(dir);
    CountingRing big(100);
    for (int k = 0; k < 40; ++k) {
      for (int i = 0; i < 37; ++i) big.add();
      s3.save(&big, [&](StateIO& w) { w.val("n", big.n); });
    }
    CHECK(s3.stats().log_bytes < 2 * 100 * 5 + 4096 + 37 * 4 + 28);
    CountingRing r(100);
    CHECK(restore(dir, r) == 40 * 37);
    CHECK(r.slots == big.slots);
    std::set<std::string> logs;
    for (auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".log") logs.insert(e.path().filename().string());
    CHECK(logs.size() <= 2);
    CHECK(!fs::exists(dir / "replay.0.log"));  // compacted away
  }
  fs::remove_all(dir);
}
