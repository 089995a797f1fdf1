#include "suite/campaign/campaign.hpp"
#include "suite/paths.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#define TOML_HEADER_ONLY 1
#define TOML_EXCEPTIONS 1
#include <toml++/toml.h>

#include "rl/algo/registry.hpp"
#include "rl/train/trial_settings.hpp"
#include "sim/core/registry.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// FNV-1a, 64 bits: a fixed, documented hash (ids must not change between versions)
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

struct Ctx {
  const std::string& file;
  [[noreturn]] void fail(const toml::node* n, const std::string& why) const {
    std::string where = file;
    if (n && n->source().begin.line > 0) where += ":" + std::to_string(n->source().begin.line);
    throw CampaignError(where + ": " + why);
  }
};

std::string str_of(const Ctx& c, const toml::node& n, const std::string& key) {
  if (auto v = n.value<std::string>()) return *v;
  c.fail(&n, "'" + key + "' must be a string");
}

double num_of(const Ctx& c, const toml::node& n, const std::string& key) {
  if (auto v = n.value<double>()) return *v;  // integers convert too
  if (auto b = n.value<bool>()) return *b ? 1.0 : 0.0;
  c.fail(&n, "'" + key + "' must be a number");
}

std::vector<std::string> strings_of(const Ctx& c, const toml::node& n, const std::string& key) {
  const toml::array* a = n.as_array();
  if (!a) c.fail(&n, "'" + key + "' must be an array of strings");
  std::vector<std::string> v;
  for (const toml::node& e : *a) v.push_back(str_of(c, e, key));
  return v;
}

// `skip`: keys of the table that are not settings (a per-algorithm table's envs and seeds)
std::map<std::string, double> settings_table(const Ctx& c, const toml::node& n, const std::string& where,
                                             const std::set<std::string>& skip = {}) {
  const toml::table* t = n.as_table();
  if (!t) c.fail(&n, "'" + where + "' must be a table of settings");
  std::map<std::string, double> m;
  for (const auto& [k, v] : *t) {
    const std::string ks(k.str());
    if (skip.count(ks)) continue;
    m[ks] = num_of(c, v, where + "." + ks);
  }
  return m;
}

// seeds = N (0 .. N-1) or seeds = [a, b, ...]
std::vector<uint64_t> seeds_of(const Ctx& c, const toml::node& s, const std::string& key) {
  std::vector<uint64_t> out;
  if (const toml::array* a = s.as_array()) {
    for (const toml::node& e : *a) {
      const double v = num_of(c, e, key);
      if (v < 0 || v != std::floor(v) || v > 1e15) c.fail(&e, key + " must be integers >= 0");
      out.push_back(uint64_t(v));
    }
    if (out.empty()) c.fail(&s, key + " must name at least one seed");
    std::set<uint64_t> seen;
    for (uint64_t v : out)
      if (!seen.insert(v).second) c.fail(&s, key + " names seed " + std::to_string(v) + " twice");
  } else {
    const double v = num_of(c, s, key);
    if (v < 1 || v != std::floor(v) || v > 10000) c.fail(&s, key + " must be a count in [1, 10000] or an array");
    for (uint64_t i = 0; i < uint64_t(v); ++i) out.push_back(i);
  }
  return out;
}

}  // namespace

const std::vector<std::string>& Campaign::envs_of(const std::string& algo) const {
  const auto it = envs_algo.find(algo);
  return it == envs_algo.end() ? envs : it->second;
}
const std::vector<uint64_t>& Campaign::seeds_of(const std::string& algo) const {
  const auto it = seeds_algo.find(algo);
  return it == seeds_algo.end() ? seeds : it->second;
}

std::string TrialSpec::folder() const { return algo + "-" + env + "-s" + std::to_string(seed) + "-" + id; }

std::vector<std::string> TrialSpec::run_args() const {
  std::vector<std::string> a = {"run", "--algo", algo, "--env", env, "--seed", std::to_string(seed), "--steps",
                                std::to_string(steps)};
  for (const auto& [k, v] : sets) {
    a.push_back("--set");
    a.push_back(k + "=" + num(v));
  }
  return a;
}

std::string trial_id(const std::string& algo, const std::string& env, uint64_t seed, long steps,
                     const std::map<std::string, double>& sets) {
  std::string canon = algo + "|" + env + "|" + std::to_string(seed) + "|" + std::to_string(steps);
  for (const auto& [k, v] : sets) canon += "|" + k + "=" + num(v);
  char b[20];
  std::snprintf(b, sizeof b, "%012llx", (unsigned long long)(fnv1a(canon) & 0xffffffffffffULL));
  return b;
}

Campaign parse_campaign(const std::string& text, const std::string& file) {
  const Ctx c{file};
  if (text.size() > kMaxCampaignBytes)
    throw CampaignError(file + ": " + std::to_string(text.size()) + " bytes; a campaign file is at most " +
                        std::to_string(kMaxCampaignBytes) + " bytes");
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw CampaignError(file + ":" + std::to_string(e.source().begin.line) + ": malformed TOML: " +
                        std::string(e.description()));
  }
  Campaign k;
  k.file = file;
  static const std::set<std::string> known = {"name",  "purpose", "estimate", "algos",      "envs",
                                              "seeds", "steps",   "normaliser", "normaliser_table", "set",
                                              "algo",  "env",   "sweep"};
  for (const auto& [key, node] : root) {
    const std::string ks(key.str());
    if (!known.count(ks)) {
      std::string list;
      for (const auto& x : known) list += (list.empty() ? "" : ", ") + x;
      c.fail(&node, "unknown key '" + ks + "' (accepted: " + list + ")");
    }
  }
  auto need = [&](const char* key) -> const toml::node& {
    const toml::node* n = root.get(key);
    if (!n) throw CampaignError(file + ": the campaign needs '" + std::string(key) + "'");
    return *n;
  };
  k.name = str_of(c, need("name"), "name");
  // the name becomes folder and file names (runs/suite-NAME, NAME.sbatch): an identifier, never a path
  {
    if (!is_identifier(k.name, kMaxNameLength))
      c.fail(&need("name"), "name must be 1-" + std::to_string(kMaxNameLength) +
                                " letters, digits, '-', '_' or '.', starting with a letter or digit (it names "
                                "folders and files; got " +
                                (k.name.size() > 80 ? "a name of " + std::to_string(k.name.size()) + " characters"
                                                    : "'" + k.name + "'") +
                                ")");
  }
  if (root.get("purpose")) k.purpose = str_of(c, *root.get("purpose"), "purpose");
  if (root.get("estimate")) k.estimate = str_of(c, *root.get("estimate"), "estimate");
  if (k.purpose.size() > kMaxTextLength || k.estimate.size() > kMaxTextLength)
    c.fail(root.get(k.purpose.size() > kMaxTextLength ? "purpose" : "estimate"),
           "purpose and estimate are at most " + std::to_string(kMaxTextLength) + " characters");
  k.algos = strings_of(c, need("algos"), "algos");
  k.envs = strings_of(c, need("envs"), "envs");
  k.seeds = seeds_of(c, need("seeds"), "seeds");
  {
    const toml::node& s = need("steps");
    const double v = num_of(c, s, "steps");
    if (v < 1 || v != std::floor(v) || v > 1e10) c.fail(&s, "steps must be an integer in [1, 1e10]");
    k.steps = long(v);
  }
  if (root.get("normaliser")) k.normaliser = str_of(c, *root.get("normaliser"), "normaliser");
  if (root.get("normaliser_table")) {
    k.normaliser_table = str_of(c, *root.get("normaliser_table"), "normaliser_table");
    if (!root.get("normaliser")) k.normaliser.clear();
  }
  if (root.get("set")) k.set_all = settings_table(c, *root.get("set"), "set");
  if (const toml::node* sw = root.get("sweep")) {
    const toml::table* t = sw->as_table();
    if (!t) c.fail(sw, "'sweep' must be a table of setting = [values]");
    for (const auto& [key, node] : *t) {
      const toml::array* a = node.as_array();
      if (!a || a->empty()) c.fail(&node, "sweep." + std::string(key.str()) + " must be a non-empty array of numbers");
      std::vector<double> vals;
      for (const toml::node& e : *a) vals.push_back(num_of(c, e, "sweep." + std::string(key.str())));
      k.sweep.emplace_back(std::string(key.str()), vals);
    }
  }

  // algorithms and envs exist
  std::set<std::string> algo_ids;
  for (const auto& a : rl::algorithms()) algo_ids.insert(a.id);
  const toml::node* an = root.get("algos");
  for (const auto& a : k.algos)
    if (!algo_ids.count(a)) {
      std::string list;
      for (const auto& x : algo_ids) list += (list.empty() ? "" : ", ") + x;
      c.fail(an, "unknown algorithm '" + a + "' (accepted: " + list + ")");
    }
  const toml::node* en = root.get("envs");
  for (const auto& e : k.envs)
    if (!sim::find_env(e)) c.fail(en, "unknown env '" + e + "' (see fdpi envs)");
  if (k.algos.empty() || k.envs.empty() || k.seeds.empty())
    throw CampaignError(file + ": the grid is empty (algos, envs and seeds must each name at least one)");
  if (!k.normaliser.empty() && !k.normaliser_table.empty())
    c.fail(root.get("normaliser"), "give normaliser or normaliser_table, not both");
  if (!k.normaliser.empty() && !algo_ids.count(k.normaliser))
    c.fail(root.get("normaliser"), "normaliser '" + k.normaliser + "' is not an algorithm");

  if (const toml::node* t = root.get("algo")) {
    const toml::table* tab = t->as_table();
    if (!tab) c.fail(t, "'algo' must hold one table per algorithm ([algo.ID])");
    for (const auto& [a, node] : *tab) {
      const std::string as(a.str());
      if (std::find(k.algos.begin(), k.algos.end(), as) == k.algos.end())
        c.fail(&node, "[algo." + as + "] names an algorithm the campaign does not run");
      k.set_algo[as] = settings_table(c, node, "algo." + as, {"envs", "seeds"});
      const toml::table* at = node.as_table();
      // a per-algorithm grid: the envs (a subset of the campaign's) and seeds this algorithm runs
      if (const toml::node* en = at->get("envs")) {
        auto v = strings_of(c, *en, "algo." + as + ".envs");
        if (v.empty()) c.fail(en, "algo." + as + ".envs must name at least one env");
        for (const auto& e : v)
          if (std::find(k.envs.begin(), k.envs.end(), e) == k.envs.end())
            c.fail(en, "algo." + as + ".envs names '" + e + "', which is not in the campaign's envs");
        k.envs_algo[as] = v;
      }
      if (const toml::node* sn = at->get("seeds")) k.seeds_algo[as] = seeds_of(c, *sn, "algo." + as + ".seeds");
    }
  }
  if (const toml::node* t = root.get("env")) {
    const toml::table* tab = t->as_table();
    if (!tab) c.fail(t, "'env' must hold one table per env ([env.ID])");
    for (const auto& [e, node] : *tab) {
      const std::string es(e.str());
      if (std::find(k.envs.begin(), k.envs.end(), es) == k.envs.end())
        c.fail(&node, "[env." + es + "] names an env the campaign does not run");
      k.set_env[es] = settings_table(c, node, "env." + es);
    }
  }

  // settings: every key must belong to some algorithm it is applied to, every value in range
  auto line_of = [&](const std::string& table, const std::string& key) -> const toml::node* {
    const toml::node* n = root.get(table);
    if (!n) return nullptr;
    if (table == "set") return n->as_table() ? n->as_table()->get(key) : n;
    return n;
  };
  for (const auto& [key, v] : k.set_all) {
    bool any = false;
    for (const auto& a : k.algos) any = any || rl::trial_settings(a).has(key);
    if (!any) c.fail(line_of("set", key), "no algorithm of the campaign has the setting '" + key + "'");
  }
  for (const auto& [key, vals] : k.sweep) {
    bool any = false;
    for (const auto& a : k.algos) any = any || rl::trial_settings(a).has(key);
    if (!any) c.fail(root.get("sweep"), "no algorithm of the campaign has the swept setting '" + key + "'");
    for (const auto& a : k.algos) {
      const rl::Settings base = rl::trial_settings(a);
      if (!base.has(key)) continue;  // swept where the algorithm has the setting
      for (double v : vals) {
        rl::Settings probe = base;
        try {
          probe.set_value(key, v, a);
        } catch (const rl::UnknownSetting& e) {
          c.fail(root.get("sweep"), e.what());
        }
      }
    }
  }
  // the grid's size, before any of it is built
  {
    double n = 0;
    for (const auto& a : k.algos) n += double(k.envs_of(a).size()) * double(k.seeds_of(a).size());
    for (const auto& [key, vals] : k.sweep) n *= double(vals.size());
    if (n > double(kMaxTrials))
      throw CampaignError(file + ": the grid has " + num(n) + " trials (algos x envs x seeds x sweep values); a "
                          "campaign holds at most " + std::to_string(kMaxTrials) + " (split it into several)");
  }
  // the sweep's combinations (one empty combination without a sweep)
  std::vector<std::map<std::string, double>> combos(1);
  for (const auto& [key, vals] : k.sweep) {
    std::vector<std::map<std::string, double>> next;
    for (const auto& base : combos)
      for (double v : vals) {
        auto m = base;
        m[key] = v;
        next.push_back(m);
      }
    combos = next;
  }
  std::set<std::string> ids;
  for (const auto& algo : k.algos) {
    const rl::Settings base = rl::trial_settings(algo);
    auto apply = [&](std::map<std::string, double>& into, const std::map<std::string, double>& from, bool strict,
                     const toml::node* where) {
      for (const auto& [key, v] : from) {
        if (!base.has(key)) {
          if (strict) c.fail(where, "'" + key + "' is not a setting of " + algo + " (see fdpi algos)");
          continue;
        }
        rl::Settings probe = base;
        try {
          probe.set_value(key, v, algo);
        } catch (const rl::UnknownSetting& e) {
          c.fail(where, e.what());
        }
        into[key] = v;
      }
    };
    for (const auto& env : k.envs_of(algo)) {
      std::map<std::string, double> sets;
      apply(sets, k.set_all, false, root.get("set"));
      if (k.set_algo.count(algo)) apply(sets, k.set_algo[algo], true, root.get("algo"));
      if (k.set_env.count(env)) apply(sets, k.set_env[env], false, root.get("env"));
      // a per-algorithm or per-env `steps` replaces the campaign's budget for those trials
      long steps = k.steps;
      if (const auto it = sets.find("steps"); it != sets.end()) {
        steps = long(it->second);
        sets.erase(it);
      }
      const std::map<std::string, double> fixed = sets;
      for (const auto& combo : combos)
      for (uint64_t seed : k.seeds_of(algo)) {
        sets = fixed;
        for (const auto& [key, v] : combo)
          if (base.has(key)) sets[key] = v;
        TrialSpec t;
        t.algo = algo;
        t.env = env;
        t.seed = seed;
        t.steps = steps;
        t.sets = sets;
        t.id = trial_id(algo, env, seed, steps, sets);
        // an algorithm without a swept setting runs once, not once per value
        if (ids.insert(t.id).second) k.trials.push_back(std::move(t));
      }
    }
  }
  return k;
}

Campaign load_campaign(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw CampaignError("cannot read the campaign file " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_campaign(ss.str(), path);
}

std::string suites_dir() {
  if (const char* e = std::getenv("FDPI_SUITES")) return e;
  const fs::path here = fs::path("data") / "suites";
  if (fs::exists(here)) return here.string();
  return (fs::path(FDPI_SOURCE_DIR) / "data" / "suites").string();
}

std::string campaign_path(const std::string& name_or_file) {
  if (name_or_file.size() > 5 && name_or_file.ends_with(".toml")) return name_or_file;
  const fs::path p = fs::path(suites_dir()) / (name_or_file + ".toml");
  if (!fs::exists(p)) {
    std::string list;
    if (fs::exists(suites_dir()))
      for (const auto& e : fs::directory_iterator(suites_dir()))
        if (e.path().extension() == ".toml") list += (list.empty() ? "" : ", ") + e.path().stem().string();
    throw CampaignError("no campaign '" + name_or_file + "' in " + suites_dir() + " (shipped: " + list +
                        "; or give a .toml file)");
  }
  return p.string();
}

}  // namespace fdpi::suite
