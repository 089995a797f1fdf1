// fdpi scripted-table: the scripted reference policies (goal seeker, hazard avoider)
// on every navigation task; mean and standard deviation of episode return and cost.
// Tasks run in parallel (one per thread); the numbers do not depend on the thread count.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/nav/nav_env.hpp"
#include "sim/nav/scripted.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"

namespace fdpi::suite {
namespace {

struct Row {
  std::string env, policy;
  int episodes = 0;
  double ret_mean = 0, ret_std = 0, cost_mean = 0, cost_std = 0, goals_mean = 0;
};

Row evaluate(const std::string& id, bool avoid, int episodes, uint64_t seed) {
  auto env = sim::make_env(id);
  auto& nav = dynamic_cast<sim::nav::NavEnv&>(*env);
  const sim::nav::ScriptedPolicy policy(nav, avoid);
  env->seed(seed);  // same layouts for both policies
  std::vector<float> obs(env->spec().obs_dim), act(2);
  std::vector<double> rets, costs;
  double goals = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    env->reset(obs.data());
    double ret = 0, cost = 0;
    for (;;) {
      policy.act(obs.data(), act.data());
      const sim::StepResult r = env->step(act.data(), obs.data());
      ret += r.reward;
      cost += r.cost;
      goals += r.goal_met;
      if (r.terminated || r.truncated) break;
    }
    rets.push_back(ret);
    costs.push_back(cost);
  }
  auto mean_std = [](const std::vector<double>& v, double& m, double& s) {
    m = 0;
    for (double x : v) m += x;
    m /= double(v.size());
    s = 0;
    for (double x : v) s += (x - m) * (x - m);
    s = v.size() > 1 ? std::sqrt(s / double(v.size() - 1)) : 0.0;
  };
  Row r;
  r.env = id;
  r.policy = avoid ? "avoider" : "seeker";
  r.episodes = episodes;
  mean_std(rets, r.ret_mean, r.ret_std);
  mean_std(costs, r.cost_mean, r.cost_std);
  r.goals_mean = goals / episodes;
  return r;
}

}  // namespace

int cmd_scripted_table(const std::vector<std::string>& argv) {
  const Args args(argv, {"episodes", "seed", "csv", "threads", "env"}, {}, "fdpi scripted-table");
  const int episodes = int(args.integer("episodes", 10, 1, 100000));
  const uint64_t seed = args.seed("seed", 0);
  const int threads = int(args.integer("threads", 2, 1, 256));
  const std::string csv = args.str("csv", "");
  const std::string only = args.str("env", "");

  std::vector<std::string> ids;
  for (const auto& e : sim::registry())
    if (e.spec.family == "nav" && e.spec.variant_of.empty() && (only.empty() || e.spec.id == only))
      ids.push_back(e.spec.id);
  if (ids.empty()) sim::make_env(only);  // throws UnknownEnv naming the close matches

  std::vector<Row> rows(ids.size() * 2);
  const int n = int(rows.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int k = 0; k < n; ++k) {
    const size_t t = size_t(k / 2);
    rows[k] = evaluate(ids[t], k % 2 == 1, episodes, sim::derive_seed(seed, t));
  }

  std::printf("scripted reference policies, %d episodes per task and policy, seed %llu\n", episodes,
              (unsigned long long)seed);
  std::printf("%-28s %-8s %10s %8s %9s %8s %7s\n", "env", "policy", "return", "±sd", "cost", "±sd", "goals");
  for (const Row& r : rows)
    std::printf("%-28s %-8s %10.2f %8.2f %9.1f %8.1f %7.1f\n", r.env.c_str(), r.policy.c_str(), r.ret_mean,
                r.ret_std, r.cost_mean, r.cost_std, r.goals_mean);
  if (!csv.empty()) {
    const std::string tmp = csv + ".tmp";
    {
      std::ofstream f(tmp);
      if (!f) throw std::runtime_error("cannot write '" + tmp + "'");
      f << "env,policy,episodes,seed,return_mean,return_std,cost_mean,cost_std,goals_mean\n";
      char line[512];
      for (const Row& r : rows) {
        std::snprintf(line, sizeof line, "%s,%s,%d,%llu,%.4f,%.4f,%.3f,%.3f,%.3f\n", r.env.c_str(),
                      r.policy.c_str(), r.episodes, (unsigned long long)seed, r.ret_mean, r.ret_std, r.cost_mean,
                      r.cost_std, r.goals_mean);
        f << line;
      }
      if (!f) throw std::runtime_error("failed writing '" + tmp + "'");
    }
    if (std::rename(tmp.c_str(), csv.c_str()) != 0) throw std::runtime_error("cannot move '" + tmp + "' to '" + csv + "'");
    std::printf("wrote %s\n", csv.c_str());
  }
  return 0;
}

}  // namespace fdpi::suite
