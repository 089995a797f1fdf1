#include "sim/core/registry.hpp"

#include <algorithm>
#include <cctype>

namespace fdpi::sim {

void register_nav_envs();  // sim/nav/register.cpp
void register_toy_envs();  // sim/toy/pendulum.cpp
void register_loco_envs();  // sim/loco/loco_env.cpp

namespace {
std::vector<RegistryEntry>& mutable_registry() {
  static std::vector<RegistryEntry> entries;
  return entries;
}

void ensure_registered() {
  static const bool done = [] {
    register_nav_envs();
    register_loco_envs();
    register_toy_envs();
    return true;
  }();
  (void)done;
}

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower((unsigned char)a[i - 1]) == std::tolower((unsigned char)b[j - 1]);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}
}  // namespace

const std::vector<RegistryEntry>& registry() {
  ensure_registered();
  return mutable_registry();
}

void register_env(EnvSpec spec, EnvFactory make) {
  mutable_registry().push_back({std::move(spec), std::move(make)});
}

const RegistryEntry* find_env(const std::string& id) {
  for (const auto& e : registry())
    if (e.spec.id == id) return &e;
  return nullptr;
}

std::vector<std::string> close_matches(const std::string& id, size_t n) {
  std::vector<std::pair<size_t, std::string>> scored;
  for (const auto& e : registry()) scored.emplace_back(edit_distance(id, e.spec.id), e.spec.id);
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (size_t i = 0; i < scored.size() && i < n; ++i) out.push_back(scored[i].second);
  return out;
}

std::unique_ptr<Env> make_env(const std::string& id) {
  if (const auto* e = find_env(id)) return e->make();
  std::string msg = "unknown env id '" + id + "'; closest registered ids:";
  for (const auto& m : close_matches(id)) msg += " " + m;
  msg += " (`fdpi envs` lists all)";
  throw UnknownEnv(msg);
}

}  // namespace fdpi::sim
