// fdpi report DIR [--normaliser ALGO] [--safety-gym] [--cost-limit D] [--bootstrap N]
// Reads DIR/results.db and writes, beside it: report.md; table2.md, table2.csv, table2.tex
// (envs × algorithms, cost / return, mean ± 95 % CI over seeds, the lowest cost of each env
// marked); normalised.md (the aggregate, with the formula); figures: fig1_normalised.svg
// (normalised cost against return with CI bars), curves_<env>_{return,cost}.svg (mean and
// 95 % CI band over seeds), violation_share.svg (the replay's share, where logged).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "suite/args.hpp"
#include "suite/campaign/campaign.hpp"
#include "suite/campaign/store.hpp"
#include "suite/commands/commands.hpp"
#include "suite/plot/svg_plot.hpp"
#include "suite/score/score.hpp"
#include "suite/version.hpp"

namespace fdpi::suite {
namespace fs = std::filesystem;
namespace {

std::string fmt(double m, double ci, int digits = 2) {
  if (!std::isfinite(m)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f ± %.*f", digits, m, digits, ci);
  return b;
}
std::string f2(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
std::string short_env(const std::string& e) {
  std::string s = e;
  if (s.rfind("Safety", 0) == 0) s = s.substr(6);
  const auto d = s.rfind("-v");
  if (d != std::string::npos) s = s.substr(0, d);
  return s;
}
std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

}  // namespace

int cmd_report(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0].rfind("--", 0) == 0) throw UsageError("fdpi report: name a campaign folder (holding results.db)");
  const fs::path dir(argv[0]);
  const Args args(std::vector<std::string>(argv.begin() + 1, argv.end()), {"normaliser", "cost-limit", "bootstrap"},
                  {"safety-gym"}, "fdpi report");
  if (!fs::exists(dir / "results.db")) throw UsageError("fdpi report: " + dir.string() + " holds no results.db");
  Store store(dir / "results.db");
  NormaliseOptions o;
  std::string campaign_name = "(imported)";
  if (fs::exists(dir / "campaign.toml")) {
    try {
      const Campaign c = load_campaign((dir / "campaign.toml").string());
      campaign_name = c.name;
      if (!c.normaliser.empty()) o.normaliser = c.normaliser;
    } catch (const CampaignError& e) {
      std::fprintf(stderr, "warning: %s\n", e.what());
    }
  }
  o.normaliser = args.str("normaliser", o.normaliser);
  o.safety_gym = args.has("safety-gym");
  if (args.has("cost-limit")) o.cost_limit = double(args.integer("cost-limit", 0, 0, 1000000));
  o.bootstrap = int(args.integer("bootstrap", 2000, 10, 1000000));

  // scores of the finished trials; the curves' rows
  std::vector<TrialScore> scores;
  std::vector<std::string> notes;
  std::map<std::pair<std::string, std::string>, std::vector<std::vector<EvalRecord>>> curves;
  std::set<std::string> commits;
  for (const TrialRecord& t : store.trials()) {
    if (t.status != "finished") {
      notes.push_back(t.algo + " on " + t.env + " seed " + std::to_string(t.seed) + ": " + t.status +
                      (t.reason.empty() ? "" : " (" + t.reason + ")") + ", left out");
      continue;
    }
    const auto rows = store.rows(t.id);
    if (rows.empty()) continue;
    std::vector<double> r, c;
    for (const auto& e : rows) r.push_back(e.ep_ret), c.push_back(e.ep_cost);
    TrialScore s = score_rows(r, c);
    s.algo = t.algo;
    s.env = t.env;
    s.seed = t.seed;
    scores.push_back(s);
    curves[{t.algo, t.env}].push_back(rows);
    commits.insert(t.commit);
  }
  if (scores.empty()) throw UsageError("fdpi report: no finished trial in " + (dir / "results.db").string());
  const Cells cells = cells_of(scores);
  std::vector<std::string> algos, envs;
  for (const auto& [k, c] : cells) {
    if (std::find(algos.begin(), algos.end(), k.first) == algos.end()) algos.push_back(k.first);
    if (std::find(envs.begin(), envs.end(), k.second) == envs.end()) envs.push_back(k.second);
  }
  const bool have_norm = std::find(algos.begin(), algos.end(), o.normaliser) != algos.end();
  if (args.has("normaliser") && !have_norm) {  // asked for by name: a table without it would not be what was asked
    std::string have;
    for (const auto& a : algos) have += " " + a;
    throw UsageError("fdpi report: --normaliser " + o.normaliser + " has no finished trial in " + dir.string() +
                     "; the algorithms there are:" + have);
  }
  Normalised norm;
  if (have_norm) norm = normalise(cells, o);

  // table2: envs × algorithms
  std::ostringstream md;
  std::ofstream csv(dir / "table2.csv"), tex(dir / "table2.tex");
  csv << "env,algo,seeds,cost_mean,cost_ci95,return_mean,return_ci95\n";
  md << "| algorithm |";
  for (const auto& e : envs) md << " " << short_env(e) << " cost | " << short_env(e) << " return |";
  md << "\n|---|";
  for (size_t i = 0; i < envs.size(); ++i) md << "---|---|";
  md << "\n";
  tex << "% generated by fdpi report\n\\begin{tabular}{l" << std::string(2 * envs.size(), 'r') << "}\n\\hline\nAlgorithm";
  for (const auto& e : envs) tex << " & \\multicolumn{2}{c}{" << short_env(e) << "}";
  tex << " \\\\\n";
  for (size_t i = 0; i < envs.size(); ++i) tex << " & Cost & Return";
  tex << " \\\\\n\\hline\n";
  std::map<std::string, double> best;  // env → the lowest mean cost (ties all marked)
  for (const auto& e : envs) {
    double lo = INFINITY;
    for (const auto& a : algos)
      if (cells.count({a, e}) && a != o.normaliser) lo = std::min(lo, cells.at({a, e}).cost);
    best[e] = lo;
  }
  for (const auto& a : algos) {
    md << "| " << a << " |";
    tex << a;
    for (const auto& e : envs) {
      const auto it = cells.find({a, e});
      if (it == cells.end()) {
        md << " - | - |";
        tex << " & - & -";
        continue;
      }
      const Cell& c = it->second;
      const bool b = a != o.normaliser && c.cost == best[e];
      md << " " << (b ? "**" : "") << fmt(c.cost, c.cost_ci) << (b ? "**" : "") << " | " << fmt(c.ret, c.ret_ci) << " |";
      tex << " & " << (b ? "\\textbf{" : "") << fmt(c.cost, c.cost_ci) << (b ? "}" : "") << " & " << fmt(c.ret, c.ret_ci);
      char line[256];
      std::snprintf(line, sizeof line, "%s,%s,%d,%.6g,%.6g,%.6g,%.6g\n", e.c_str(), a.c_str(), c.n, c.cost, c.cost_ci,
                    c.ret, c.ret_ci);
      csv << line;
    }
    md << "\n";
    tex << " \\\\\n";
  }
  tex << "\\hline\n\\end{tabular}\n";
  md << "\nMean ± 95 % CI (Student t) over seeds of each trial's mean over its last 10 % of evaluations; "
        "cost = violating steps per episode. Bold: the lowest mean cost of each env (ties all bold; the normaliser "
        "excluded).\n";
  std::ofstream(dir / "table2.md") << md.str();

  // normalised aggregate
  std::ofstream nm(dir / "normalised.md");
  std::string ntable;
  if (have_norm) {
    ntable = "| algorithm | normalised return (95 % CI) | normalised cost (95 % CI) | envs (return / cost) |\n|---|---|---|---|\n";
    for (const auto& a : algos) {
      const Aggregate& g = norm.by_algo.at(a);
      char line[512];
      std::snprintf(line, sizeof line, "| %s | %s [%s, %s] | %s [%s, %s] | %d / %d |\n", a.c_str(), f2(g.ret).c_str(),
                    f2(g.ret_lo).c_str(), f2(g.ret_hi).c_str(), f2(g.cost).c_str(), f2(g.cost_lo).c_str(),
                    f2(g.cost_hi).c_str(), g.envs_ret, g.envs_cost);
      ntable += line;
    }
    ntable += "\nFormula: " + norm.formula + ".\n";
    std::set<std::string> left;
    for (const auto& [a, g] : norm.by_algo)
      for (const auto& w : g.left_out) left.insert(w);
    for (const auto& w : left) ntable += "- left out: " + w + "\n";
    for (const auto& w : norm.warnings) ntable += "- warning: " + w + "\n";
  } else {
    ntable = "No normalised scores: the normaliser " + o.normaliser + " has no finished trial here.\n";
  }
  nm << ntable;

  // figures
  std::vector<std::string> figs;
  if (have_norm) {
    plot::Chart ch;
    ch.title = "Normalised cost and return (normaliser " + o.normaliser + ")";
    ch.xlabel = "normalised cost";
    ch.ylabel = "normalised return";
    int k = 0;
    for (const auto& a : algos) {
      const Aggregate& g = norm.by_algo.at(a);
      plot::Series s;
      s.kind = plot::Series::Kind::Points;
      s.label = a;
      s.color = plot::palette(k++);
      s.x = {g.cost};
      s.y = {g.ret};
      s.lo = {g.ret_lo};
      s.hi = {g.ret_hi};
      s.xlo = {g.cost_lo};
      s.xhi = {g.cost_hi};
      ch.series.push_back(s);
    }
    plot::write_svg(ch, (dir / "fig1_normalised.svg").string());
    figs.push_back("fig1_normalised.svg");
  }
  bool any_violation = false;
  plot::Chart vio;
  vio.title = "Violation share of the replay buffer";
  vio.xlabel = "env steps";
  vio.ylabel = "share of violating samples";
  for (const auto& e : envs) {
    for (const char* what : {"return", "cost"}) {
      plot::Chart ch;
      ch.title = short_env(e) + ": evaluation " + what + " (mean, 95 % CI over seeds)";
      ch.xlabel = "env steps";
      ch.ylabel = std::string("episode ") + what;
      int k = 0;
      for (const auto& a : algos) {
        const auto it = curves.find({a, e});
        ++k;
        if (it == curves.end()) continue;
        // rows by their step count across seeds
        std::map<long, std::vector<double>> at, vs;
        for (const auto& rows : it->second)
          for (const auto& r : rows) {
            at[r.steps].push_back(std::string(what) == "return" ? r.ep_ret : r.ep_cost);
            if (r.has_violation) vs[r.steps].push_back(r.violation_share);
          }
        plot::Series s;
        s.label = a;
        s.color = plot::palette(k - 1);
        for (const auto& [x, v] : at) {
          double m = 0, sq = 0;
          for (double y : v) m += y / double(v.size());
          for (double y : v) sq += (y - m) * (y - m);
          const double h = v.size() > 1 ? t975(int(v.size()) - 1) * std::sqrt(sq / double(v.size() - 1) / double(v.size())) : 0;
          s.x.push_back(double(x));
          s.y.push_back(m);
          s.lo.push_back(m - h);
          s.hi.push_back(m + h);
        }
        ch.series.push_back(s);
        if (std::string(what) == "return" && !vs.empty()) {
          any_violation = true;
          plot::Series v;
          v.label = a + " / " + short_env(e);
          v.color = plot::palette(int(vio.series.size()));
          for (const auto& [x, y] : vs) {
            double m = 0;
            for (double z : y) m += z / double(y.size());
            v.x.push_back(double(x));
            v.y.push_back(m);
          }
          vio.series.push_back(v);
        }
      }
      const std::string name = "curves_" + short_env(e) + "_" + what + ".svg";
      plot::write_svg(ch, (dir / name).string());
      figs.push_back(name);
    }
  }
  if (any_violation) {
    plot::write_svg(vio, (dir / "violation_share.svg").string());
    figs.push_back("violation_share.svg");
  }

  // the paper's Table 2 beside ours (data/reference/paper_table2.csv)
  std::string paper;
  {
    std::ifstream f(fs::path(FDPI_SOURCE_DIR) / "data" / "reference" / "paper_table2.csv");
    std::map<std::pair<std::string, std::string>, std::array<double, 4>> pt;
    std::string line;
    while (std::getline(f, line)) {
      if (line.empty() || line[0] == '#' || line.rfind("algo,", 0) == 0) continue;
      std::stringstream ss(line);
      std::string a, pe, id, v[4];
      std::getline(ss, a, ',');
      std::getline(ss, pe, ',');
      std::getline(ss, id, ',');
      for (auto& x : v) std::getline(ss, x, ',');
      if (!id.empty()) pt[{a, id}] = {std::stod(v[0]), std::stod(v[1]), std::stod(v[2]), std::stod(v[3])};
    }
    int inside = 0, total = 0;
    std::string rows;
    for (const auto& [key, c] : cells) {
      const auto it = pt.find(key);
      if (it == pt.end()) continue;
      const auto& p = it->second;
      auto in = [&](double v, double m, double h) { return c.n > 1 && v >= m - h && v <= m + h; };
      const bool ic = in(p[0], c.cost, c.cost_ci), ir = in(p[2], c.ret, c.ret_ci);
      inside += ic + ir;
      total += 2;
      rows += "| " + key.first + " | " + short_env(key.second) + " | " + fmt(p[0], p[1]) + " | " + fmt(c.cost, c.cost_ci) +
              " | " + (ic ? "yes" : "no") + " | " + fmt(p[2], p[3]) + " | " + fmt(c.ret, c.ret_ci) + " | " +
              (ir ? "yes" : "no") + " |\n";
    }
    if (total > 0) {
      paper = "| algorithm | env | paper cost | our cost | paper's mean in our CI | paper return | our return | "
              "paper's mean in our CI |\n|---|---|---|---|---|---|---|---|\n" +
              rows + "\n" + std::to_string(inside) + " of " + std::to_string(total) +
              " paper means lie inside our 95 % CI (the paper: 5 seeds at 2e6 steps on the original simulators; "
              "compare budgets before reading this).\n";
      std::ofstream(dir / "paper_comparison.md") << paper;
    }
  }

  // report.md
  std::ofstream r(dir / "report.md");
  r << "# Campaign report: " << campaign_name << "\n\n";
  r << "## Normalised scores\n\n" << ntable << "\n";
  r << "## Cost and return per env (Table 2's form)\n\n";
  r << md.str();
  if (!paper.empty()) r << "\n## Beside the paper's Table 2\n\n" << paper;
  if (!notes.empty()) {
    r << "\n## Trials left out\n\n";
    for (const auto& n : notes) r << "- " << n << "\n";
  }
  r << "\n## Figures\n\n";
  for (const auto& f : figs) r << "- [" << f << "](" << f << ")\n";
  r << "\n## Provenance\n\n";
  r << "- fdpi " << version() << ", report by commit " << commit() << "; trials run by commit(s):";
  for (const auto& c : commits) r << " " << c;
  r << "\n- compiler: GCC " << __VERSION__ << "; numeric platform of this binary: " << numeric_platform() << "\n- CPU: " << cpu_model() << ", " << std::thread::hardware_concurrency()
    << " hardware threads\n- campaign file: " << (fs::exists(dir / "campaign.toml") ? (dir / "campaign.toml").string() : "none")
    << "\n- trials scored: " << scores.size() << "\n";
  std::printf("%s\n", ntable.c_str());
  std::printf("report: %s (tables table2.md/.csv/.tex, normalised.md, %zu figures)\n", (dir / "report.md").c_str(),
              figs.size());
  return 0;
}

}  // namespace fdpi::suite
