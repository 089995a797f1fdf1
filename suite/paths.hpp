// The suite's one rule for names it reads from files and paths it writes (docs/suite.md,
// "Names, paths and limits"):
// - a name that becomes part of a file name (a campaign's name, a Slurm partition or account)
//   is an identifier: 1 to a stated length of letters, digits, '-', '_' and '.', starting with
//   a letter or digit; never a path;
// - every path composed from such a name is resolved (made absolute, '.' and '..' folded) and
//   must stay inside the folder the user named, or the command stops before writing anything;
// - text written into a shell script is one single-quoted word, refused if it holds a
//   newline, a NUL or a single quote.
#pragma once
#include <filesystem>
#include <string>
#include <string_view>

namespace fdpi::suite {

// letters, digits, '-', '_', '.' (and `extra`, e.g. "," for a list of partitions), the first
// a letter or digit, 1..max characters
bool is_identifier(std::string_view s, size_t max, std::string_view extra = "");

// root / rel, resolved; a UsageError naming `what` when rel is absolute or the result is not
// strictly inside root
std::filesystem::path inside(const std::filesystem::path& root, const std::filesystem::path& rel, const std::string& what);

// s as one single-quoted shell word; a UsageError naming `what` when it cannot be one
std::string shell_word(const std::string& s, const std::string& what);

}  // namespace fdpi::suite
