#include "suite/cluster/shard.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <regex>

#include "rl/train/trial_settings.hpp"
#include "suite/args.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

// env samples per second of one trial on one core at the default network sizes, from the
// README's benchmark tables (bench_update, bench_env); SAC-FDPI and SAC-FPI as measured in
// the 1e6-sample PointGoal1 trials after Adam's fix (one trial per core, 2026-12-15)
double samples_per_second(const std::string& algo, const std::string& env) {
  const bool loco = env.find("Velocity") != std::string::npos;
  if (algo == "sac-fdpi" || algo == "sac-fdpi-paper") return 92.0;  // one update per 2 samples
  if (algo == "sac-fpi") return 129.0;
  if (algo == "sac" || algo == "dsac-t-pen") return 2 * (loco ? 160.0 : 180.0);
  if (algo == "sac-lag") return 2 * 110.0;
  if (algo == "fcsrl") return 2780.0;
  return loco ? 6000.0 : 11000.0;  // the on-policy family, rollout + update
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
  return double(t.steps) / samples_per_second(t.algo, t.env) * trial_threads(t);
}

}  // namespace fdpi::suite
