#include "suite/cluster/shard.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numeric>
#include <regex>

#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"
#include "suite/args.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

// One trial's seconds per env sample on one core: a part that does not depend on the networks
// (env steps, evaluation, replay sampling) and a part that scales with the networks' GEMM work
// per row, obs·h + h² for a two-layer MLP of width h on obs inputs, and with the batch:
//   s(h, obs, batch) = fixed + (s_default − fixed) · (obs·h + h²)/(60·256 + 256²) · batch/256.
// s_default is one trial per core at the default width (256) on PointGoal1 (obs 60), as measured
// in the 1e6-sample trials after Adam's fix (2026-12-15) and the benchmark tables; `fixed` is
// solved from the same algorithm's measured 64-unit trials (the quick and ci campaigns'
// stores, data/results/: SAC-FDPI 542 samples/s on PointGoal1, SAC-Lag 1207, FCSRL 9800). The
// on-policy family was measured at its default width (64) only, so it is not scaled.
struct Rate {
  double default_s;  // seconds per sample at width 256, batch 256, obs 60
  double fixed_s;    // of which the part that does not scale with the networks
};

Rate rate_of(const std::string& algo, bool loco) {
  if (algo == "sac-fdpi" || algo == "sac-fdpi-paper") return {1 / 92.0, 0.00087};  // one update per 2 samples
  if (algo == "sac-fpi") return {1 / 129.0, 0.00087 * 92.0 / 129.0};  // SAC-FDPI's share, not measured at 64
  if (algo == "sac-lag") return {1 / 220.0, 0.00043};
  if (algo == "sac" || algo == "dsac-t-pen") return {1 / (2 * (loco ? 160.0 : 180.0)), 0.00043 * 220.0 / 360.0};
  if (algo == "fcsrl") return {1 / 2780.0, 0.000074};
  return {0, 0};
}

double seconds_per_sample(const TrialSpec& t) {
  const bool loco = t.env.find("Velocity") != std::string::npos;
  const Rate r = rate_of(t.algo, loco);
  if (r.default_s == 0) return 1 / (loco ? 6000.0 : 11000.0);  // the on-policy family, rollout + update
  const rl::Settings s = rl::trial_settings(t.algo);
  auto setting = [&](const char* k) {
    const auto it = t.sets.find(k);
    return it != t.sets.end() ? it->second : s.has(k) ? s[k] : 0.0;
  };
  const double h = setting("hidden"), batch = setting("batch");
  static std::map<std::string, int> obs_of;  // one env built per id, for its observation size
  auto it = obs_of.find(t.env);
  if (it == obs_of.end()) it = obs_of.emplace(t.env, sim::make_env(t.env)->spec().obs_dim).first;
  const double obs = it->second;
  const double width = h > 0 ? (obs * h + h * h) / (60.0 * 256 + 256.0 * 256) : 1.0;
  const double rows = batch > 0 ? batch / 256.0 : 1.0;
  return r.fixed_s + (r.default_s - r.fixed_s) * width * rows;
}

long parse_count(const std::string& s, const std::string& what) {
  if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
    throw UsageError(what + " must be a whole number, got '" + s + "'");
  return std::stol(s);
}

}  // namespace

std::string Shard::label() const { return std::to_string(index) + "-of-" + std::to_string(count); }

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) throw UsageError("--shard takes I/N (shard I of N, 0 <= I < N), got '" + text + "'");
  const long i = parse_count(text.substr(0, slash), "--shard's I"), n = parse_count(text.substr(slash + 1), "--shard's N");
  if (n < 1 || n > 100000) throw UsageError("--shard's N must be in [1, 100000], got " + std::to_string(n));
  if (i >= n) throw UsageError("--shard's I must be below N (shards are 0 … N-1), got " + text);
  return Shard{int(i), int(n)};
}

std::optional<Shard> shard_from_slurm() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  if (!id) return std::nullopt;
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  if (!count) throw UsageError("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not: give --shard I/N");
  const long i = parse_count(id, "SLURM_ARRAY_TASK_ID") - (min ? parse_count(min, "SLURM_ARRAY_TASK_MIN") : 0);
  const long n = parse_count(count, "SLURM_ARRAY_TASK_COUNT");
  if (i < 0 || i >= n)
    throw UsageError("the Slurm array task " + std::string(id) + " is not one of " + std::to_string(n) +
                     " consecutive tasks (an array with gaps or a step, e.g. --array=0-9:2, needs --shard I/N)");
  return Shard{int(i), int(n)};
}

std::vector<int> assign_shards(const std::vector<TrialSpec>& trials, int n) {
  std::vector<size_t> order(trials.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::vector<double> cost(trials.size());
  for (size_t i = 0; i < trials.size(); ++i) cost[i] = trial_core_seconds(trials[i]);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (cost[a] != cost[b]) return cost[a] > cost[b];
    return trials[a].id < trials[b].id;
  });
  std::vector<double> load(size_t(std::max(n, 1)), 0.0);
  std::vector<int> owner(trials.size(), 0);
  for (size_t i : order) {
    const size_t s = size_t(std::min_element(load.begin(), load.end()) - load.begin());  // the first least loaded
    owner[i] = int(s);
    load[s] += cost[i];
  }
  return owner;
}

std::string store_file(const std::optional<Shard>& shard) {
  return shard ? "results.shard-" + shard->label() + ".db" : "results.db";
}

std::vector<std::string> shard_stores(const std::string& dir, std::vector<Shard>* shards) {
  static const std::regex re(R"(results\.shard-([0-9]+)-of-([0-9]+)\.db)");
  std::vector<std::pair<std::pair<int, int>, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, re)) found.push_back({{std::stoi(m[2]), std::stoi(m[1])}, e.path().string()});
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  if (shards) shards->clear();
  for (const auto& [k, p] : found) {
    out.push_back(p);
    if (shards) shards->push_back(Shard{k.second, k.first});
  }
  return out;
}

int trial_threads(const TrialSpec& t) {
  const auto it = t.sets.find("threads");
  if (it != t.sets.end()) return std::max(1, int(it->second));
  const rl::Settings s = rl::trial_settings(t.algo);
  return s.has("threads") ? std::max(1, s.integer("threads")) : 1;
}

double trial_core_seconds(const TrialSpec& t) {
  return double(t.steps) * seconds_per_sample(t) * trial_threads(t);
}

}  // namespace fdpi::suite
