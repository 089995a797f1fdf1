// fdpi regress DIR --reference FILE [--update [--statistic S] [--sides-return W] [--sides-cost W]]
//              [--tolerance-return T] [--tolerance-cost T]
// Compares a campaign folder's finished trials (results.db) with a reference file of per-seed
// scores (JSON: campaign, normaliser, statistic, tolerance {return, cost}, commit, scores[]).
// Exit 1 with a table when a regression or (two-sided) a change is shown (suite/score/regress.hpp),
// 0 otherwise;
// --update writes the reference from this campaign instead (deliberately). The statistic is
// each trial's score: "last-10%" (the paper's: the mean of the last tenth of its evaluation
// rows; the default) or "curve-mean" (the mean of every evaluation row: the area under the
// learning curve, which averages many more episodes). The sides of each test: "worse" (the
// default: a return drop, a cost rise) or "both" (a move either way; the better direction is
// reported as a change, to be recorded deliberately if it is meant).
//
// fdpi regress DIR --golden FILE [--update]
// The exact tier: every finished trial's progress rows (all columns but Time/*, as written,
// i.e. every number exactly) against the golden rows FILE holds for this binary's numeric
// platform (suite/version.hpp). Exit 1 naming the first differing row and columns of each
// trial that moved; a platform FILE has no rows for is reported and skipped (exit 0), since
// another compiler or instruction set gives other bits; --update records this platform's rows.
// Columns added since a platform's rows were recorded are named and left out of the comparison;
// a golden column that is gone is a move.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>
#include <nlohmann/json.hpp>

#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "rl/train/checkpoint.hpp"
#include "suite/commands/commands.hpp"
#include "suite/run_folder.hpp"
#include "suite/score/regress.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

namespace {


std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  size_t a = 0;
  for (;;) {
    const size_t b = line.find(',', a);
    out.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) return out;
    a = b + 1;
  }
}

// a trial's progress rows without the Time/* columns (wall-clock, never reproducible); the
// first line is the header
std::vector<std::string> exact_rows(const fs::path& csv) {
  std::ifstream f(csv);
  if (!f) throw std::runtime_error("cannot read " + csv.string());
  std::vector<std::string> out;
  std::vector<bool> keep;
  for (std::string line; std::getline(f, line);) {
    const auto cells = split_csv(line);
    if (keep.empty())
      for (const auto& c : cells) keep.push_back(c.rfind("Time/", 0) != 0);
    if (cells.size() != keep.size())
      throw std::runtime_error(csv.string() + ": row " + std::to_string(out.size()) + " has " +
                               std::to_string(cells.size()) + " cells, the header " + std::to_string(keep.size()));
    std::string r;
    for (size_t i = 0; i < cells.size(); ++i)
      if (keep[i]) r += (r.empty() ? "" : ",") + cells[i];
    out.push_back(r);
  }
  if (out.empty()) throw std::runtime_error(csv.string() + " is empty");
  return out;
}

// the trial's folder: beside results.db under its own name, else where the store says
fs::path trial_folder(const fs::path& dir, const TrialRecord& t) {
  const fs::path here = dir / fs::path(t.folder).filename();
  return fs::exists(here / "progress.csv") ? here : fs::path(t.folder);
}

// the rows `got` on the columns of the header `want_header`, in its order, when it has every one of
// them (columns added since the golden rows were recorded are left out of the comparison);
// `got` unchanged when the headers are equal or a golden column is missing
std::vector<std::string> on_golden_columns(const std::string& want_header, const std::vector<std::string>& got,
                                           std::set<std::string>& added) {
  if (got.empty() || got[0] == want_header) return got;
  const auto want = split_csv(want_header), have = split_csv(got[0]);
  std::vector<size_t> pick;
  for (const auto& c : want) {
    const auto it = std::find(have.begin(), have.end(), c);
    if (it == have.end()) return got;  // a column is gone: the headers differ
    pick.push_back(size_t(it - have.begin()));
  }
  for (const auto& c : have)
    if (std::find(want.begin(), want.end(), c) == want.end()) added.insert(c);
  std::vector<std::string> out;
  for (const auto& row : got) {
    const auto cells = split_csv(row);
    std::string r;
    for (size_t i : pick) r += (r.empty() ? "" : ",") + cells[i];
    out.push_back(r);
  }
  return out;
}

// the first difference between two row lists, as text; empty when they are equal
std::string first_difference(const std::vector<std::string>& want, const std::vector<std::string>& got) {
  if (want.empty() || got.empty() || want[0] != got[0])
    return "the columns differ: golden " + (want.empty() ? "(none)" : want[0]) + " | now " + (got.empty() ? "(none)" : got[0]);
  const auto head = split_csv(want[0]);
  for (size_t r = 1; r < std::max(want.size(), got.size()); ++r) {
    if (r >= want.size()) return "row " + std::to_string(r) + " is new (golden has " + std::to_string(want.size() - 1) + " rows)";
    if (r >= got.size()) return "row " + std::to_string(r) + " is missing (now " + std::to_string(got.size() - 1) + " rows)";
    if (want[r] == got[r]) continue;
    const auto a = split_csv(want[r]), b = split_csv(got[r]);
    std::string d = "row " + std::to_string(r) + " (" + head[0] + " " + a[0] + "):";
    int shown = 0, moved = 0;
    for (size_t i = 0; i < head.size() && i < a.size() && i < b.size(); ++i) {
      if (a[i] == b[i]) continue;
      ++moved;
      if (shown < 4) d += " " + head[i] + " " + a[i] + " -> " + b[i] + ";", ++shown;
    }
    if (moved > shown) d += " and " + std::to_string(moved - shown) + " more columns";
    return d;
  }
  return "";
}

int golden(const fs::path& dir, Store& store, const std::string& path, bool update) {
  const std::string platform = numeric_platform();
  nlohmann::ordered_json file = nlohmann::ordered_json::object();
  if (fs::exists(path)) {
    std::ifstream f(path);
    try {
      file = nlohmann::ordered_json::parse(f);
      if (!file.is_object() || (file.contains("platforms") && !file["platforms"].is_object())) throw std::runtime_error("not an object");
    } catch (const std::exception& e) {
      throw UsageError("fdpi regress: " + path + " is not a golden-rows file: " + e.what());
    }
  } else if (!update) {
    throw UsageError("fdpi regress: no golden-rows file " + path + " (--golden FILE --update writes one)");
  }
  // this campaign's rows, keyed by algorithm / env / seed
  std::map<std::string, std::pair<std::string, std::vector<std::string>>> now;
  for (const TrialRecord& t : store.trials()) {
    if (t.status != "finished") continue;
    now[t.algo + " " + t.env + " s" + std::to_string(t.seed)] = {t.id, exact_rows(trial_folder(dir, t) / "progress.csv")};
  }
  if (now.empty()) throw UsageError("fdpi regress: no finished trial in " + (dir / "results.db").string());
  if (update) {
    nlohmann::ordered_json p;
    p["commit"] = commit();
    p["created"] = utc_now();
    nlohmann::ordered_json trials = nlohmann::ordered_json::object();
    for (const auto& [key, v] : now) trials[key] = {{"id", v.first}, {"rows", v.second}};
    p["trials"] = trials;
    if (!file.contains("platforms")) file["platforms"] = nlohmann::ordered_json::object();
    file["platforms"][platform] = p;
    rl::write_file_atomic(path, file.dump(1) + "\n");
    std::printf("golden rows of %zu trials for platform '%s' written to %s\n", now.size(), platform.c_str(), path.c_str());
    return 0;
  }
  if (!file.contains("platforms") || !file["platforms"].contains(platform)) {
    std::string known;
    if (file.contains("platforms"))
      for (const auto& [k, v] : file["platforms"].items()) known += "\n  " + k;
    std::printf("golden rows: %s has none for this binary's numeric platform\n  %s\nit has:%s\nskipped: bits "
                "cannot be compared across platforms (record this one with --golden %s --update)\n",
                path.c_str(), platform.c_str(), known.empty() ? " none" : known.c_str(), path.c_str());
    return 0;
  }
  const auto& g = file["platforms"][platform];
  int moved = 0, same = 0;
  std::map<std::string, bool> seen;
  std::set<std::string> added;  // columns of this campaign the golden rows do not have
  try {
    for (const auto& [key, v] : g.at("trials").items()) {
      seen[key] = true;
      const auto it = now.find(key);
      if (it == now.end()) {
        std::printf("MOVED   %s: not in this campaign\n", key.c_str());
        ++moved;
        continue;
      }
      const auto want = v.at("rows").get<std::vector<std::string>>();
      const std::string d =
          first_difference(want, want.empty() ? it->second.second : on_golden_columns(want[0], it->second.second, added));
      const std::string id = v.at("id").get<std::string>();
      if (id != it->second.first) {
        std::printf("MOVED   %s: other settings (trial id %s, golden %s)%s%s\n", key.c_str(), it->second.first.c_str(),
                    id.c_str(), d.empty() ? "" : "; ", d.c_str());
        ++moved;
      } else if (!d.empty()) {
        std::printf("MOVED   %s: %s\n", key.c_str(), d.c_str());
        ++moved;
      } else {
        ++same;
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw UsageError("fdpi regress: " + path + " is not a golden-rows file: " + e.what());
  }
  for (const auto& [key, v] : now)
    if (!seen.count(key)) std::printf("MOVED   %s: not in the golden rows\n", key.c_str()), ++moved;
  std::printf("golden rows (%s, platform '%s', recorded by commit %s): %d trials bit for bit the same, %d moved\n",
              path.c_str(), platform.c_str(), g.value("commit", std::string("?")).c_str(), same, moved);
  if (!added.empty()) {
    std::string cols;
    for (const auto& c : added) cols += (cols.empty() ? "" : ", ") + c;
    std::printf("compared on the golden rows' columns; not in them (newer columns, not compared): %s\n", cols.c_str());
  }
  if (moved)
    std::printf("the numbers changed: if that is intended, record them with fdpi regress %s --golden %s --update\n",
                dir.c_str(), path.c_str());
  return moved ? 1 : 0;
}

// the numeric platform a trial ran on, from its folder's config.json ("" when the folder or the field is gone)
std::string trial_platform(const fs::path& dir, const TrialRecord& t) {
  const fs::path cfg = trial_folder(dir, t) / "config.json";
  try {
    if (fs::exists(cfg)) {
      const nlohmann::json c = read_json(cfg);
      if (c.is_object() && c.contains("platform") && c["platform"].is_string()) return c["platform"].get<std::string>();
    }
  } catch (const std::exception&) {
  }
  return "";
}

// a set of commits or platforms as one field: "a | b", "unknown" when empty
std::string join_field(const std::set<std::string>& v) {
  std::string o;
  for (const auto& x : v) o += (o.empty() ? "" : " | ") + x;
  return o.empty() ? std::string("unknown") : o;
}

// a minimum detectable effect as printed: "0.120 (16 %)" (its share of the reference's value), "-" if none
std::string mde_cell(double x, double ref) {
  char b[64];
  if (std::isnan(x)) return "-";
  if (std::abs(ref) > 1e-9) std::snprintf(b, sizeof b, "%.3f (%.0f %%)", x, 100 * x / std::abs(ref));
  else std::snprintf(b, sizeof b, "%.3f", x);
  return b;
}

}  // namespace

// the reference's record of the gate's power: per algorithm the MDEs (unpaired, and paired when a
// replicate gives them) and the reference's normalised values
nlohmann::ordered_json mde_json(const RegressResult& self) {
  nlohmann::ordered_json p = nlohmann::ordered_json::object();
  auto num = [](double x) { return std::isnan(x) ? nlohmann::ordered_json() : nlohmann::ordered_json(x); };
  for (const auto& l : self.lines) {
    p[l.algo] = {{"return_drop", num(l.ret.mde)}, {"cost_rise", num(l.cost.mde)}};
    if (!std::isnan(l.ret.mde_paired) || !std::isnan(l.cost.mde_paired)) {
      p[l.algo]["return_drop_paired"] = num(l.ret.mde_paired);
      p[l.algo]["cost_rise_paired"] = num(l.cost.mde_paired);
    }
    p[l.algo]["reference_return"] = l.ret.ref;
    p[l.algo]["reference_cost"] = l.cost.ref;
  }
  return p;
}

int cmd_regress(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi regress: name a campaign folder (holding results.db)");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()),
                  {"reference", "golden", "statistic", "sides-return", "sides-cost", "tolerance-return", "tolerance-cost"},
                  {"update", "record-replicate"}, "fdpi regress");
  if (args.has("update") && args.has("record-replicate"))
    throw UsageError("fdpi regress: --update writes a new reference, --record-replicate adds a replicate to an existing "
                     "one: give one of them");
  if (args.has("golden") && args.has("record-replicate"))
    throw UsageError("fdpi regress: --record-replicate goes with --reference FILE (scores), not --golden");
  if (args.has("golden") == args.has("reference"))
    throw UsageError("fdpi regress: give either --reference FILE (scores) or --golden FILE (exact rows)");
  if (!fs::exists(dir / "results.db")) throw UsageError("fdpi regress: " + dir.string() + " holds no results.db");
  Store store(dir / "results.db");
  if (args.has("golden")) return golden(dir, store, args.required("golden"), args.has("update"));
  const std::string ref_path = args.required("reference");
  // the statistic: --statistic when writing a reference, else the reference's own
  // and the sides of each test, likewise: the reference's "sides" {"return": W, "cost": W}
  std::string statistic = "last-10%", sides_ret = "worse", sides_cost = "worse";
  auto read_sides = [&](const nlohmann::json& f) {
    if (!f.is_object() || !f.contains("sides")) return;
    if (!f["sides"].is_object())
      throw UsageError("fdpi regress: " + ref_path + ": sides must be an object {\"return\": W, \"cost\": W}");
    if (f["sides"].contains("return")) sides_ret = json_string(f["sides"], "return", ref_path, "sides");
    if (f["sides"].contains("cost")) sides_cost = json_string(f["sides"], "cost", ref_path, "sides");
  };
  nlohmann::json j = nlohmann::json::object();
  if (!args.has("update")) {
    if (!fs::exists(ref_path)) throw UsageError("fdpi regress: no reference file " + ref_path + " (--update writes one)");
    j = read_json(ref_path);
    for (const char* o : {"statistic", "sides-return", "sides-cost"})
      if (args.has(o))
        throw UsageError(std::string("fdpi regress: --") + o + " is chosen when the reference is written (--update); " +
                         ref_path + " says which one it holds");
    if (j.is_object() && j.contains("statistic")) statistic = json_string(j, "statistic", ref_path);
    read_sides(j);
  } else {
    if (fs::exists(ref_path)) {
      const nlohmann::json old = read_json(ref_path);
      if (old.is_object() && old.contains("statistic")) statistic = json_string(old, "statistic", ref_path);
      read_sides(old);
    }
    if (args.has("statistic")) statistic = args.str("statistic", "");
    if (args.has("sides-return")) sides_ret = args.str("sides-return", "");
    if (args.has("sides-cost")) sides_cost = args.str("sides-cost", "");
  }
  if (statistic != "last-10%" && statistic != "curve-mean")
    throw UsageError("fdpi regress: unknown statistic '" + statistic + "' (accepted: last-10%, curve-mean)");
  for (const std::string* w : {&sides_ret, &sides_cost})
    if (*w != "worse" && *w != "both")
      throw UsageError("fdpi regress: unknown sides '" + *w + "' for the " + (w == &sides_ret ? "return" : "cost") +
                       " (accepted: worse, both)");
  // a campaign folder's scores are its campaign's: the trials its campaign.toml names (a store may also
  // hold trials of an earlier definition of the campaign, e.g. seeds it no longer runs); so for --update
  // and for a check
  std::set<std::string> campaign_ids;
  size_t outside = 0;
  std::string folder_campaign = "(imported)", folder_normaliser = "ppo";  // --update records them
  if (fs::exists(dir / "campaign.toml")) {
    try {
      const Campaign c = load_campaign((dir / "campaign.toml").string());
      for (const TrialSpec& t : c.trials) campaign_ids.insert(t.id);
      folder_campaign = c.name;
      if (!c.normaliser.empty()) folder_normaliser = c.normaliser;
    } catch (const CampaignError& e) {
      throw UsageError("fdpi regress: " + std::string(e.what()) + " (the folder's campaign.toml names the trials compared)");
    }
  }
  auto in_campaign = [&](const TrialRecord& t) { return campaign_ids.empty() || campaign_ids.count(t.id) > 0; };
  std::vector<TrialScore> cur;
  for (const TrialRecord& t : store.trials()) {
    if (t.status != "finished") continue;
    if (!in_campaign(t)) {
      ++outside;
      continue;
    }
    const auto rows = store.rows(t.id);
    if (rows.empty()) continue;
    std::vector<double> r, c;
    for (const auto& e : rows) r.push_back(e.ep_ret), c.push_back(e.ep_cost);
    TrialScore s = statistic == "curve-mean" ? score_all_rows(r, c) : score_rows(r, c);
    s.algo = t.algo, s.env = t.env, s.seed = t.seed;
    cur.push_back(s);
  }
  if (cur.empty() && outside > 0)
    throw UsageError("fdpi regress: none of the " + std::to_string(outside) + " finished trial(s) in " +
                     (dir / "results.db").string() + " is one that " + (dir / "campaign.toml").string() + " names");
  if (cur.empty()) throw UsageError("fdpi regress: no finished trial in " + (dir / "results.db").string());
  auto tol = [&](const char* key, const nlohmann::json& j, double fallback) {
    const std::string opt = std::string("tolerance-") + key;
    if (args.has(opt)) {
      char* end = nullptr;
      const std::string v = args.str(opt, "");
      const double x = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(x >= 0)) throw UsageError("fdpi regress: --" + opt + " must be a number >= 0");
      return x;
    }
    if (!j.is_object() || !j.contains("tolerance")) return fallback;
    if (!j["tolerance"].is_object()) throw UsageError("fdpi regress: " + ref_path + ": tolerance must be an object {return, cost}");
    try {
      return j["tolerance"].contains(key) ? json_number(j["tolerance"], key, ref_path, "tolerance") : fallback;
    } catch (const UsageError& e) {
      throw UsageError(std::string("fdpi regress: ") + e.what());
    }
  };
  if (args.has("update")) {
    nlohmann::json old = fs::exists(ref_path) ? read_json(ref_path) : nlohmann::json::object();
    if (!old.is_object()) old = nlohmann::json::object();
    nlohmann::ordered_json j;
    j["campaign"] = folder_campaign;
    j["normaliser"] = folder_normaliser;
    j["statistic"] = statistic;
    j["sides"] = {{"return", sides_ret}, {"cost", sides_cost}};
    j["tolerance"] = {{"return", tol("return", old, 0.1)}, {"cost", tol("cost", old, 0.1)}};
    std::set<std::string> ran_by;  // the commits that ran the trials (not the one writing this file)
    for (const TrialRecord& t : store.trials())
      if (t.status == "finished" && in_campaign(t)) ran_by.insert(t.commit);
    std::string commits;
    for (const auto& c : ran_by) commits += (commits.empty() ? "" : " ") + c;
    j["commit"] = commits;
    {  // the platforms that ran the trials (not the one writing this file): each trial folder's; a score
       // the old reference holds with the same bits keeps the old reference's platforms
      std::map<std::tuple<std::string, std::string, uint64_t>, std::pair<double, double>> kept;
      std::set<std::string> old_platforms, platforms;
      if (old.contains("scores") && old["scores"].is_array() && old.contains("platform") && old["platform"].is_string()) {
        for (const auto& o : old["scores"])
          if (o.is_object() && o.contains("algo") && o["algo"].is_string() && o.contains("env") && o["env"].is_string() &&
              o.contains("seed") && o["seed"].is_number_unsigned() && o.contains("ret") && o["ret"].is_number() &&
              o.contains("cost") && o["cost"].is_number())
            kept[{o["algo"].get<std::string>(), o["env"].get<std::string>(), o["seed"].get<uint64_t>()}] = {
                o["ret"].get<double>(), o["cost"].get<double>()};
        const std::string op = old["platform"].get<std::string>();
        for (size_t a = 0; a <= op.size();) {
          const size_t b = std::min(op.find(" | ", a), op.size());
          // an "unknown for N trial(s) ..." part names no platform: those scores are looked up again
          if (b > a && op.compare(a, 7, "unknown") != 0) old_platforms.insert(op.substr(a, b - a));
          a = b + 3;
        }
      }
      std::map<std::tuple<std::string, std::string, uint64_t>, TrialRecord> rec;
      for (const TrialRecord& t : store.trials())
        if (t.status == "finished" && in_campaign(t)) rec[{t.algo, t.env, t.seed}] = t;
      int unknown = 0;
      for (const auto& s : cur) {
        const auto k = std::make_tuple(s.algo, s.env, s.seed);
        const auto o = kept.find(k);
        if (o != kept.end() && o->second.first == s.ret && o->second.second == s.cost && !old_platforms.empty()) {
          platforms.insert(old_platforms.begin(), old_platforms.end());
          continue;
        }
        const auto r = rec.find(k);
        const std::string p = r == rec.end() ? "" : trial_platform(dir, r->second);
        if (p.empty()) ++unknown;
        else platforms.insert(p);
      }
      std::string field = platforms.empty() ? "" : join_field(platforms);
      if (unknown > 0)
        field += (field.empty() ? "" : " | ") + std::string("unknown for ") + std::to_string(unknown) +
                 " trial(s) (their folders are not in " + dir.string() + ")";
      j["platform"] = field.empty() ? std::string("unknown") : field;
    }
    j["created"] = utc_now();
    j["scores"] = nlohmann::ordered_json::array();
    for (const auto& s : cur)
      j["scores"].push_back({{"algo", s.algo}, {"env", s.env}, {"seed", s.seed}, {"ret", s.ret}, {"cost", s.cost}});
    {  // the power of the gate this reference makes (the campaign compared with itself)
      const double tr0 = j["tolerance"]["return"].get<double>(), tc0 = j["tolerance"]["cost"].get<double>();
      RegressOptions ro;
      ro.normaliser = folder_normaliser, ro.tol_ret = tr0, ro.tol_cost = tc0, ro.two_sided_ret = sides_ret == "both";
      ro.two_sided_cost = sides_cost == "both";
      j["minimum_detectable_effect"] = mde_json(regress(cur, cur, ro));
    }
    rl::write_file_atomic(ref_path, j.dump(1) + "\n");
    std::printf("reference %s rewritten from %s: %zu trial scores\n", ref_path.c_str(), dir.c_str(), cur.size());
    if (outside > 0)
      std::printf("note: %zu finished trial(s) of the store are not in %s (not the campaign's now): left out\n", outside,
                  (dir / "campaign.toml").c_str());
    if (old.contains("replicate"))
      std::printf("note: the old reference's replicate is dropped (it replicated the old scores); run the campaign on "
                  "another numeric platform and record it with --record-replicate\n");
    return 0;
  }
  // a verdict needs something to compare: the reference's scores, its normaliser's among them,
  // and at least one algorithm on an env both sides hold (exit 2 otherwise, saying which)
  auto read_scores = [&](const nlohmann::json& arr, const std::string& key) {
    std::vector<TrialScore> out;
    size_t i = 0;
    for (const auto& s : arr) {
      const std::string where = key + "[" + std::to_string(i++) + "]";
      TrialScore t;
      t.algo = json_string(s, "algo", ref_path, where);
      t.env = json_string(s, "env", ref_path, where);
      t.seed = json_uint(s, "seed", ref_path, where);
      t.ret = json_number(s, "ret", ref_path, where);
      t.cost = json_number(s, "cost", ref_path, where);
      out.push_back(t);
    }
    return out;
  };
  std::vector<TrialScore> ref, rep;
  try {
    if (!j.is_object() || !j.contains("scores") || !j["scores"].is_array())
      throw UsageError(ref_path + ": scores must be an array of per-seed scores");
    ref = read_scores(j["scores"], "scores");
  } catch (const UsageError& e) {
    throw UsageError("fdpi regress: " + std::string(e.what()) + " (not a reference file; --update writes one)");
  }
  if (j.contains("replicate")) {  // the same seeds run again on another platform: the paired test's spread
    if (!j["replicate"].is_object() || !j["replicate"].contains("scores") || !j["replicate"]["scores"].is_array())
      throw UsageError("fdpi regress: " + ref_path +
                       ": replicate must be an object whose scores are an array of per-seed scores "
                       "(--record-replicate writes it)");
    try {
      rep = read_scores(j["replicate"]["scores"], "replicate.scores");
    } catch (const UsageError& e) {
      throw UsageError("fdpi regress: " + std::string(e.what()));
    }
  }
  if (ref.empty()) throw UsageError("fdpi regress: " + ref_path + " holds no scores: there is nothing to compare with");
  const std::string normaliser = j.contains("normaliser") ? json_string(j, "normaliser", ref_path) : "ppo";
  std::set<std::string> ref_algos, ref_norm_envs, cur_cells;
  for (const auto& s : ref) {
    ref_algos.insert(s.algo);
    if (s.algo == normaliser) ref_norm_envs.insert(s.env);
  }
  if (ref_norm_envs.empty())
    throw UsageError("fdpi regress: " + ref_path + " holds no scores of its normaliser " + normaliser +
                     ", so nothing can be normalised");
  for (const auto& s : cur) cur_cells.insert(s.algo + "\n" + s.env);
  std::set<std::string> comparable;
  for (const auto& s : ref)
    if (ref_norm_envs.count(s.env) && cur_cells.count(s.algo + "\n" + s.env)) comparable.insert(s.algo);
  if (comparable.empty()) {
    std::string have, want;
    for (const auto& a : ref_algos) want += ' ', want += a;
    std::set<std::string> ca;
    for (const auto& s : cur) ca.insert(s.algo + " on " + s.env);
    for (const auto& a : ca) have += have.empty() ? " " : ", ", have += a;
    throw UsageError("fdpi regress: no algorithm of " + ref_path + " (" + want.substr(1) + ") has finished trials in " +
                     dir.string() + " on an env the reference normalises; this campaign has:" + have);
  }
  const double tr = tol("return", j, 0.1), tc = tol("cost", j, 0.1);
  RegressOptions ro;
  ro.normaliser = normaliser, ro.tol_ret = tr, ro.tol_cost = tc;
  ro.two_sided_ret = sides_ret == "both", ro.two_sided_cost = sides_cost == "both";
  if (args.has("record-replicate")) {
    // the reference's seeds run again (on another numeric platform): every reference trial must be
    // here, and the scores must differ somewhere, or there is no spread to measure
    std::map<std::tuple<std::string, std::string, uint64_t>, const TrialScore*> have;
    for (const auto& s : cur) have[{s.algo, s.env, s.seed}] = &s;
    std::vector<TrialScore> got;
    std::string missing;
    int n_missing = 0;
    bool differs = false;
    for (const auto& s : ref) {
      const auto it = have.find({s.algo, s.env, s.seed});
      if (it == have.end()) {
        if (++n_missing <= 5) missing += (missing.empty() ? "" : ", ") + s.algo + " on " + s.env + " seed " + std::to_string(s.seed);
        continue;
      }
      got.push_back(*it->second);
      differs = differs || it->second->ret != s.ret || it->second->cost != s.cost;
    }
    if (n_missing > 0)
      throw UsageError("fdpi regress: --record-replicate needs a finished trial of every seed of the reference in " +
                       dir.string() + "; " + std::to_string(n_missing) + " of " + std::to_string(ref.size()) +
                       " are missing: " + missing + (n_missing > 5 ? ", ..." : "") +
                       " (run the reference's campaign, with its seeds, into that folder)");
    if (!differs)
      throw UsageError("fdpi regress: " + dir.string() + " gives the reference's scores on every seed (the same binary on "
                       "the same numeric platform gives the same bits): it measures no spread; run the campaign on "
                       "another numeric platform (another instruction set or compiler)");
    std::set<std::string> platforms, commits;
    std::set<std::tuple<std::string, std::string, uint64_t>> want;
    for (const auto& s : ref) want.insert({s.algo, s.env, s.seed});
    for (const TrialRecord& t : store.trials()) {
      if (t.status != "finished" || !want.count({t.algo, t.env, t.seed})) continue;
      commits.insert(t.commit);
      const std::string p = trial_platform(dir, t);
      if (!p.empty()) platforms.insert(p);
    }
    std::ifstream in(ref_path);
    nlohmann::ordered_json oj = nlohmann::ordered_json::parse(in);  // keeps the file's key order
    nlohmann::ordered_json rj;
    rj["commit"] = join_field(commits);
    rj["platform"] = join_field(platforms);
    rj["created"] = utc_now();
    rj["scores"] = nlohmann::ordered_json::array();
    for (const auto& s : got)
      rj["scores"].push_back({{"algo", s.algo}, {"env", s.env}, {"seed", s.seed}, {"ret", s.ret}, {"cost", s.cost}});
    oj["replicate"] = rj;
    const RegressResult self = regress(ref, ref, ro, got);
    oj["minimum_detectable_effect"] = mde_json(self);
    rl::write_file_atomic(ref_path, oj.dump(1) + "\n");
    std::printf("replicate of %zu trial scores from %s recorded in %s (platform %s; the reference's: %s)\n", got.size(),
                dir.c_str(), ref_path.c_str(), rj["platform"].get<std::string>().c_str(),
                j.contains("platform") && j["platform"].is_string() ? j["platform"].get<std::string>().c_str() : "?");
    std::printf("%-16s %22s %22s\n", "algorithm", "paired return MDE", "paired cost MDE");
    for (const auto& l : self.lines)
      std::printf("%-16s %22s %22s\n", l.algo.c_str(), mde_cell(l.ret.mde_paired, l.ret.ref).c_str(),
                  mde_cell(l.cost.mde_paired, l.cost.ref).c_str());
    return 0;
  }
  const RegressResult r = regress(cur, ref, ro, rep);
  std::printf("regression check of %s against %s (reference commit %s; statistic %s; normalised by the reference's %s "
              "means; tolerance return %g, cost %g; Student t tests, %s; paired by seed where this campaign's "
              "seeds are the reference's, Holm over %d comparisons at a family-wise %g %%: the first at %.3g %%)\n",
              dir.c_str(), ref_path.c_str(),
              j.contains("commit") && j["commit"].is_string() ? j["commit"].get<std::string>().c_str() : "?",
              statistic.c_str(), normaliser.c_str(), tr, tc,
              (std::string("return ") + (ro.two_sided_ret ? "two-sided (a move either way)" : "one-sided (down)") +
               ", cost " + (ro.two_sided_cost ? "two-sided" : "one-sided (up)"))
                  .c_str(),
              r.comparisons,
              100 * ro.alpha, 100 * r.level);
  std::printf("%-16s %8s %8s %25s %8s | %8s %8s %25s %8s  %s\n", "algorithm", "ref ret", "ret", "diff [bounds]", "p",
              "ref cost", "cost", "diff [bounds]", "p", "verdict");
  auto cell = [](const RegressTest& t) {
    char b[96];
    std::snprintf(b, sizeof b, "%+.3f [%+.3f, %+.3f]%s", t.diff, t.lo, t.hi, t.paired ? "*" : " ");
    return std::string(b);
  };
  auto pv = [](double p) {
    char b[32];
    if (std::isnan(p)) return std::string("-");
    std::snprintf(b, sizeof b, p < 1e-4 ? "%.1e" : "%.4f", p);
    return std::string(b);
  };
  // what moved, in words: "return down", "cost up" (worse), "return up", "cost down" (better)
  auto moves = [](const RegressLine& l) {
    std::string m;
    if (l.ret.flagged) m += l.ret.worse ? "return down" : "return up";
    if (l.cost.flagged) m += std::string(m.empty() ? "" : ", ") + (l.cost.worse ? "cost up" : "cost down");
    return m;
  };
  auto label = [](const RegressLine& l) {  // the table's verdict
    std::string m;
    if (l.ret.flagged) m += l.ret.worse ? "RETURN DROP" : "RETURN RISE";
    if (l.cost.flagged) m += std::string(m.empty() ? "" : ", ") + (l.cost.worse ? "COST RISE" : "COST DROP");
    return m;
  };
  for (const auto& l : r.lines) {
    const std::string v = label(l);
    std::printf("%-16s %8.3f %8.3f %25s %8s | %8.3f %8.3f %25s %8s  %s\n", l.algo.c_str(), l.ret.ref, l.ret.cur,
                cell(l.ret).c_str(), pv(l.ret.p).c_str(), l.cost.ref, l.cost.cur, cell(l.cost).c_str(),
                pv(l.cost.p).c_str(), v.empty() ? "ok" : v.c_str());
  }
  std::printf("(bounds: diff -/+ t se at Holm's first level, %.3g %% one-sided, %.3g %% per side two-sided; *: paired "
              "by seed)\n",
              100 * r.level, 50 * r.level);
  // the gate's power: paired (from the reference's replicate) when this comparison is paired and the
  // reference has one, and always unpaired (from the reference's per-seed spread)
  bool any_paired = false;
  for (const auto& l : r.lines) any_paired = any_paired || (l.ret.paired && !std::isnan(l.ret.mde_paired));
  std::printf("\nthe gate's power: the smallest shift of the normalised mean it flags with probability >= 80 %% "
              "(minimum detectable effect; its share of the reference's value). Unpaired: from the reference's "
              "per-seed spread with this campaign's seeds%s\n",
              any_paired ? "; paired (the test made here): from the spread of the reference's replicate (its seeds run "
                           "again on another numeric platform) minus the reference, seed by seed"
                         : (rep.empty() ? " (the reference has no replicate for a paired figure)" : ""));
  const std::string rh = ro.two_sided_ret ? "return move" : "return drop", ch = ro.two_sided_cost ? "cost move" : "cost rise";
  if (any_paired)
    std::printf("%-16s %9s %22s %22s %22s %22s\n", "algorithm", "seeds", (rh + ", paired").c_str(),
                (ch + ", paired").c_str(), (rh + ", unpaired").c_str(), (ch + ", unpaired").c_str());
  else
    std::printf("%-16s %9s %22s %22s\n", "algorithm", "seeds", rh.c_str(), ch.c_str());
  for (const auto& l : r.lines) {
    const std::string n = std::to_string(l.seeds) + "/" + std::to_string(l.ref_seeds);
    auto one_seed = [&](const RegressTest& t, double x) { return std::isnan(t.mde) ? std::string("(one seed)") : mde_cell(x, t.ref); };
    if (any_paired)
      std::printf("%-16s %9s %22s %22s %22s %22s\n", l.algo.c_str(), n.c_str(),
                  (l.ret.paired ? mde_cell(l.ret.mde_paired, l.ret.ref) : std::string("(unpaired)")).c_str(),
                  (l.cost.paired ? mde_cell(l.cost.mde_paired, l.cost.ref) : std::string("(unpaired)")).c_str(),
                  one_seed(l.ret, l.ret.mde).c_str(), one_seed(l.cost, l.cost.mde).c_str());
    else
      std::printf("%-16s %9s %22s %22s\n", l.algo.c_str(), n.c_str(), one_seed(l.ret, l.ret.mde).c_str(),
                  one_seed(l.cost, l.cost.mde).c_str());
  }
  std::printf("(seeds: this campaign's trials compared / the reference's%s)\n",
              any_paired ? "; a paired -: the replicate holds the reference's bits on every seed of that algorithm "
                           "(its numbers do not depend on the platform), so no paired spread was measured"
                         : "");
  for (const auto& l : r.lines)
    if (l.seeds < l.ref_seeds)
      std::printf("note: %s: %d of the reference's %d trials compared%s; its power is that of those trials\n",
                  l.algo.c_str(), l.seeds, l.ref_seeds,
                  l.ret.paired ? " (paired: the reference side is its values on those seeds)" : "");
  if (outside > 0)
    std::printf("note: %zu finished trial(s) of the store are not in %s (not the campaign's now): not compared\n",
                outside, (dir / "campaign.toml").c_str());
  std::printf("\n");
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  if (!r.missing.empty()) {  // a reference cell left out is a check not made, never a pass
    std::string m;
    for (const auto& c : r.missing) m += m.empty() ? "" : ", ", m += c;
    std::printf("NOT CHECKED: %s (in the reference, no finished trial here)\n", m.c_str());
  }
  std::printf("%s\n", r.regressed ? "REGRESSION: see the table above"
                     : r.failed    ? "CHANGED: a significant move that is not a return drop or a cost rise (table above; "
                                     "a return that rises is how a constraint that stopped binding shows first); if it "
                                     "is meant, record the reference again (--update)"
                     : r.missing.empty()
                         ? "no regression shown"
                         : "INCOMPLETE: no regression shown on what was compared, the rest was not checked");
  // the verdict in plain words, one line
  int same = 0;
  std::string moved;
  for (const auto& l : r.lines) {
    if (!l.ret.flagged && !l.cost.flagged) {
      ++same;
      continue;
    }
    if (!moved.empty()) moved += ", ";
    moved += l.algo + " (" + moves(l) + ")";
  }
  const int n = int(r.lines.size());
  std::printf("verdict: %s on %d of %d algorithms (tolerance %g return, %g cost, normalised; family-wise %g %%)%s%s\n",
              moved.empty() ? "matches the committed reference within tolerance" : "differs from the committed reference",
              moved.empty() ? same : n - same, n, tr, tc, 100 * ro.alpha, moved.empty() ? "" : ": ", moved.c_str());
  if (!r.missing.empty()) std::printf("         %zu reference cells not checked (above)\n", r.missing.size());
  return r.failed || !r.missing.empty() ? 1 : 0;
}

}  // namespace fdpi::suite
