// fdpi regress DIR --reference FILE [--update] [--bootstrap N] [--tolerance-return T] [--tolerance-cost T]
// Compares a campaign folder's finished trials (results.db) with a reference file of per-seed
// scores (JSON: campaign, normaliser, tolerance {return, cost}, commit, scores[]). Exit 1 with
// a table when a regression is shown (suite/score/regress.hpp), 0 otherwise; --update writes
// the reference from this campaign instead (deliberately).
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "suite/commands/commands.hpp"
#include "suite/run_folder.hpp"
#include "suite/score/regress.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;

int cmd_regress(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi regress: name a campaign folder (holding results.db)");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()),
                  {"reference", "bootstrap", "tolerance-return", "tolerance-cost"}, {"update"}, "fdpi regress");
  const std::string ref_path = args.required("reference");
  if (!fs::exists(dir / "results.db")) throw UsageError("fdpi regress: " + dir.string() + " holds no results.db");
  Store store(dir / "results.db");
  std::vector<TrialScore> cur;
  for (const TrialRecord& t : store.trials()) {
    if (t.status != "finished") continue;
    const auto rows = store.rows(t.id);
    if (rows.empty()) continue;
    std::vector<double> r, c;
    for (const auto& e : rows) r.push_back(e.ep_ret), c.push_back(e.ep_cost);
    TrialScore s = score_rows(r, c);
    s.algo = t.algo, s.env = t.env, s.seed = t.seed;
    cur.push_back(s);
  }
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
    return j.contains("tolerance") ? j["tolerance"].value(key, fallback) : fallback;
  };
  if (args.has("update")) {
    nlohmann::json old = fs::exists(ref_path) ? read_json(ref_path) : nlohmann::json::object();
    nlohmann::ordered_json j;
    std::string campaign = "(imported)";
    std::string normaliser = "ppo";
    if (fs::exists(dir / "campaign.toml")) {
      const Campaign c = load_campaign((dir / "campaign.toml").string());
      campaign = c.name;
      if (!c.normaliser.empty()) normaliser = c.normaliser;
    }
    j["campaign"] = campaign;
    j["normaliser"] = normaliser;
    j["tolerance"] = {{"return", tol("return", old, 0.1)}, {"cost", tol("cost", old, 0.1)}};
    j["commit"] = commit();
    const std::time_t now = std::time(nullptr);
    char b[32];
    std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    j["created"] = b;
    j["scores"] = nlohmann::ordered_json::array();
    for (const auto& s : cur)
      j["scores"].push_back({{"algo", s.algo}, {"env", s.env}, {"seed", s.seed}, {"ret", s.ret}, {"cost", s.cost}});
    std::ofstream f(ref_path);
    if (!f) throw std::runtime_error("cannot write " + ref_path);
    f << j.dump(1) << "\n";
    std::printf("reference %s rewritten from %s: %zu trial scores\n", ref_path.c_str(), dir.c_str(), cur.size());
    return 0;
  }
  if (!fs::exists(ref_path)) throw UsageError("fdpi regress: no reference file " + ref_path + " (--update writes one)");
  const nlohmann::json j = read_json(ref_path);
  std::vector<TrialScore> ref;
  try {
    for (const auto& s : j.at("scores")) {
      TrialScore t;
      t.algo = s.at("algo").get<std::string>();
      t.env = s.at("env").get<std::string>();
      t.seed = s.at("seed").get<uint64_t>();
      t.ret = s.at("ret").get<double>();
      t.cost = s.at("cost").get<double>();
      ref.push_back(t);
    }
  } catch (const std::exception& e) {
    throw UsageError("fdpi regress: " + ref_path + " is not a reference file: " + e.what());
  }
  const std::string normaliser = j.value("normaliser", std::string("ppo"));
  const double tr = tol("return", j, 0.1), tc = tol("cost", j, 0.1);
  const int boot = int(args.integer("bootstrap", 4000, 100, 1000000));
  const RegressResult r = regress(cur, ref, normaliser, tr, tc, boot, 0);
  std::printf("regression check of %s against %s (reference commit %s; normalised by the reference's %s means; "
              "tolerance return %g, cost %g; %d bootstrap resamples)\n",
              dir.c_str(), ref_path.c_str(), j.value("commit", std::string("?")).c_str(), normaliser.c_str(), tr, tc,
              boot);
  std::printf("%-16s %9s %9s %28s | %9s %9s %28s  %s\n", "algorithm", "ref ret", "ret", "diff [95% CI]", "ref cost",
              "cost", "diff [95% CI]", "verdict");
  for (const auto& l : r.lines) {
    char a[64], b[64];
    std::snprintf(a, sizeof a, "%+.3f [%+.3f, %+.3f]", l.d_ret, l.d_ret_lo, l.d_ret_hi);
    std::snprintf(b, sizeof b, "%+.3f [%+.3f, %+.3f]", l.d_cost, l.d_cost_lo, l.d_cost_hi);
    std::printf("%-16s %9.3f %9.3f %28s | %9.3f %9.3f %28s  %s\n", l.algo.c_str(), l.ref_ret, l.cur_ret, a, l.ref_cost,
                l.cur_cost, b,
                l.ret_drop && l.cost_rise ? "RETURN DROP, COST RISE"
                : l.ret_drop              ? "RETURN DROP"
                : l.cost_rise             ? "COST RISE"
                                          : "ok");
  }
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  std::printf("%s\n", r.failed ? "REGRESSION: see the table above" : "no regression shown");
  return r.failed ? 1 : 0;
}

}  // namespace fdpi::suite
