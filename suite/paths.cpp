#include "suite/paths.hpp"

#include <algorithm>
#include <cctype>

#include "suite/args.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

bool is_identifier(std::string_view s, size_t max, std::string_view extra) {
  if (s.empty() || s.size() > max || !std::isalnum((unsigned char)s[0])) return false;
  return std::all_of(s.begin(), s.end(), [&](char ch) {
    return std::isalnum((unsigned char)ch) || ch == '-' || ch == '_' || ch == '.' || extra.find(ch) != extra.npos;
  });
}

fs::path inside(const fs::path& root, const fs::path& rel, const std::string& what) {
  const fs::path r = fs::absolute(root).lexically_normal();
  if (rel.empty() || rel.is_absolute()) throw UsageError(what + " '" + rel.string() + "' must be a name inside " + r.string());
  const fs::path p = (r / rel).lexically_normal();
  const fs::path back = p.lexically_relative(r);
  if (back.empty() || *back.begin() == ".." || *back.begin() == ".")
    throw UsageError(what + " '" + rel.string() + "' leads outside " + r.string());
  return p;
}

std::string shell_word(const std::string& s, const std::string& what) {
  if (s.find_first_of(std::string("\n\r'\0", 4)) != std::string::npos)
    throw UsageError(what + " holds a newline, a NUL or a single quote, which a batch script cannot carry safely: " +
                     s.substr(0, 80));
  return "'" + s + "'";
}

}  // namespace fdpi::suite
