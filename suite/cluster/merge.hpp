// Merging results stores (the shards of a campaign, or stores from several machines) into one.
// A trial present in several stores is one trial when its results agree (every evaluation
// row, every column but the Time/* ones); a finished copy wins over an unfinished one, and of
// unfinished copies the one with more rows; two finished copies whose results differ are a
// MergeConflict naming both stores and the first difference. The merged store is written to a
// temporary file and renamed over the target, so a failed merge leaves the target as it was.
#pragma once
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace fdpi::suite {

struct MergeConflict : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct MergeResult {
  int stores = 0, trials = 0, duplicates = 0, superseded = 0;
};

MergeResult merge_stores(const std::vector<std::filesystem::path>& sources, const std::filesystem::path& target);

}  // namespace fdpi::suite
