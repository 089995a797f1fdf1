// Shards of a campaign: a deterministic partition of its trials into N parts balanced by the
// estimated cost of each trial (not by count), so that N independent `fdpi suite run --shard
// I/N` processes (a Slurm job array's tasks, say) together run every trial exactly once.
// Each shard writes its own store, results.shard-I-of-N.db, beside the trial folders;
// `fdpi suite merge` gathers them into one results.db.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "suite/campaign/campaign.hpp"

namespace fdpi::suite {

struct Shard {
  int index = 0, count = 1;  // 0 <= index < count
  std::string label() const;  // "I-of-N"
};

// "I/N" with 0 <= I < N <= 100000; a UsageError says what was wrong
Shard parse_shard(const std::string& text);
// the shard of a Slurm array task: SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of
// SLURM_ARRAY_TASK_COUNT; nothing outside an array job; a UsageError when they are malformed
std::optional<Shard> shard_from_slurm();

// the owner (0 … n−1) of every trial: longest estimated trial first onto the least loaded
// shard (ties: the lower shard), the trials ordered by cost, then id; the same for every caller
std::vector<int> assign_shards(const std::vector<TrialSpec>& trials, int n);

// the store of a campaign folder: results.db, or results.shard-I-of-N.db for a shard
std::string store_file(const std::optional<Shard>& shard);
// the shard stores a folder holds (results.shard-*-of-*.db), sorted; their shard in `shards`
std::vector<std::string> shard_stores(const std::string& dir, std::vector<Shard>* shards = nullptr);

// estimated core-seconds of a trial on this machine type, from measured trial throughputs,
// scaled by its networks' width, the env's observation size and the batch (shard.cpp)
double trial_core_seconds(const TrialSpec& t);
// threads a trial uses (its `threads` setting, else the algorithm's default, else 1)
int trial_threads(const TrialSpec& t);

}  // namespace fdpi::suite
