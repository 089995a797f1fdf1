// fdpi play: run a fixed policy (random, zero, scripted avoider, or goal seeker) on one env,
// print per-episode return, cost, length and steps/s, and optionally draw the first
// episode.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/nav/nav_env.hpp"
#include "sim/nav/scripted.hpp"
#include "sim/render/render.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"

namespace fdpi::suite {

int cmd_play(const std::vector<std::string>& argv) {
  const Args args(argv, {"env", "policy", "episodes", "seed", "render"}, {}, "fdpi play");
  const std::string id = args.required("env");
  const std::string policy = args.str("policy", "scripted");
  if (policy != "random" && policy != "zero" && policy != "scripted" && policy != "seeker")
    throw UsageError("fdpi play: --policy must be random, zero, scripted or seeker, got '" + policy + "'");
  const int episodes = int(args.integer("episodes", 1, 1, 1000000));
  const uint64_t seed = args.seed("seed", 0);
  const std::string render = args.str("render", "");
  if (!render.empty() && !(render.size() > 4 && (render.ends_with(".svg") || render.ends_with(".png"))))
    throw UsageError("fdpi play: --render must name a .svg or .png file, got '" + render + "'");

  std::unique_ptr<sim::Env> env = sim::make_env(id);  // UnknownEnv names the close matches
  const sim::EnvSpec& spec = env->spec();
  auto* nav = dynamic_cast<sim::nav::NavEnv*>(env.get());
  const bool fixed = policy == "random" || policy == "zero";  // no observation read
  if (!fixed && !nav)
    throw UsageError("fdpi play: the scripted policies exist for navigation envs only; use --policy random or zero");
  if (!render.empty() && !nav)
    throw UsageError("fdpi play: --render draws navigation envs only (" + spec.id + " is a " + spec.family + " env)");
  std::unique_ptr<sim::nav::ScriptedPolicy> scripted;
  if (nav && !fixed) {
    try {
      scripted = std::make_unique<sim::nav::ScriptedPolicy>(*nav, policy == "scripted");
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("fdpi play: ") + e.what() + "; --policy random or zero works on every env");
    }
  }

  env->seed(sim::derive_seed(seed, 0));
  sim::Rng act_rng(sim::derive_seed(seed, 1));
  std::vector<float> obs(spec.obs_dim), act(spec.act_dim);
  std::printf("%s, policy %s, seed %llu\n", spec.id.c_str(), policy.c_str(), (unsigned long long)seed);
  // entries: the steps that cost after one that did not (hazard visits, for a hazard task)
  std::printf("%8s %10s %8s %7s %6s %7s %10s\n", "episode", "return", "cost", "length", "goals", "entries", "steps/s");
  double sum_ret = 0, sum_cost = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    env->reset(obs.data());
    std::unique_ptr<sim::render::Trace> trace;
    if (ep == 0 && !render.empty() && nav) trace = std::make_unique<sim::render::Trace>(sim::render::begin_trace(*nav));
    double ret = 0, cost = 0;
    int len = 0, goals = 0, entries = 0;
    float prev_cost = 0.f;
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      if (scripted) {
        scripted->act(obs.data(), act.data());
      } else if (policy == "zero") {
        std::fill(act.begin(), act.end(), 0.f);
      } else {
        for (int i = 0; i < spec.act_dim; ++i) act[i] = float(act_rng.uniform(spec.act_low[i], spec.act_high[i]));
      }
      const sim::StepResult r = env->step(act.data(), obs.data());
      ret += r.reward;
      cost += r.cost;
      goals += r.goal_met;
      entries += r.cost > 0 && prev_cost == 0;
      prev_cost = r.cost;
      ++len;
      if (trace) sim::render::record_step(*trace, *nav, r.cost, r.goal_met);
      if (r.terminated || r.truncated) break;
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%8d %10.3f %8.0f %7d %6d %7d %10.0f\n", ep, ret, cost, len, goals, entries, len / secs);
    sum_ret += ret;
    sum_cost += cost;
    if (trace) {
      sim::render::end_trace(*trace, *nav);
      sim::render::write_trace(*trace, render);
      std::printf("wrote %s (episode 0)\n", render.c_str());
    }
  }
  std::printf("mean return %.3f, mean cost %.2f over %d episodes\n", sum_ret / episodes, sum_cost / episodes,
              episodes);
  return 0;
}

}  // namespace fdpi::suite
