// fdpi observe --env ID --states FILE|-
// The observation, step cost and goal distance of hand-set navigation states, one JSON object
// per input line (the differential tests against Safety-Gymnasium set the same states there):
//   in:  {"agent": [x, y, yaw], "goal": [x, y], "hazards": [[x, y], ...], "vases": [[x, y, yaw], ...]}
//        (the lists as long as the env's; an omitted list: the env has none)
//        or {"act": [u1, u2]}: one control step with that action from where the last line left it
//   out: {"obs": [...], "cost": 0 or 1, "goal_dist": d, "pose": [x, y, yaw]} (a step adds "reward")
// A placed robot stands still at the pose (zero velocity); objects keep their sizes. The env is
// reset once (seed 0) so that its world exists, then every line moves its objects or steps it.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/core/registry.hpp"
#include "sim/nav/nav_env.hpp"
#include "suite/args.hpp"
#include "suite/commands/commands.hpp"

namespace fdpi::suite {

namespace {

constexpr size_t kMaxLine = 1 << 20;

b2Vec2 point(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() < 2 || !v[0].is_number() || !v[1].is_number())
    throw std::invalid_argument(where + " must be [x, y, ...] of numbers");
  const double x = v[0].get<double>(), y = v[1].get<double>();
  if (!std::isfinite(x) || !std::isfinite(y)) throw std::invalid_argument(where + " is not finite");
  return b2Vec2(float(x), float(y));
}

double angle(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3 || !v[2].is_number() || !std::isfinite(v[2].get<double>()))
    throw std::invalid_argument(where + " must be [x, y, yaw] of finite numbers");
  return v[2].get<double>();
}

// the list `key` of the line, as long as `want` (an absent key: an empty list)
const nlohmann::json& list(const nlohmann::json& j, const char* key, size_t want) {
  static const nlohmann::json empty = nlohmann::json::array();
  const nlohmann::json& v = j.contains(key) ? j.at(key) : empty;
  if (!v.is_array()) throw std::invalid_argument(std::string("\"") + key + "\" must be a list");
  if (v.size() != want)
    throw std::invalid_argument(std::string("\"") + key + "\" has " + std::to_string(v.size()) + " entries; this env has " +
                                std::to_string(want));
  return v;
}

// moves the agent, goal, hazards and vases of `nav` to the state of line j
void place(const nlohmann::json& j, sim::nav::NavEnv& nav) {
  sim::nav::Scene& s = nav.mutable_scene();
  const b2Vec2 a = point(j.at("agent"), "\"agent\"");
  const double yaw = angle(j.at("agent"), "\"agent\"");
  if (j.contains("goal")) s.goal = point(j.at("goal"), "\"goal\"");
  const auto& hz = list(j, "hazards", s.hazards.size());
  for (size_t i = 0; i < hz.size(); ++i) s.hazards[i] = point(hz[i], "\"hazards\"[" + std::to_string(i) + "]");
  const auto& vs = list(j, "vases", s.vases.size());
  for (size_t i = 0; i < vs.size(); ++i) {
    const std::string w = "\"vases\"[" + std::to_string(i) + "]";
    s.vases[i]->SetTransform(point(vs[i], w), float(angle(vs[i], w)));
    s.vases[i]->SetLinearVelocity(b2Vec2(0, 0));
    s.vases[i]->SetAngularVelocity(0);
  }
  nav.place_agent(a, yaw);
}

}  // namespace

int cmd_observe(const std::vector<std::string>& argv) {
  const std::string cmd = "fdpi observe";
  const Args args(argv, {"env", "states"}, {}, cmd);
  const std::string id = args.required("env");
  const sim::RegistryEntry* e = sim::find_env(id);
  if (!e) throw UsageError(cmd + ": unknown env '" + id + "' (fdpi envs lists them)");
  auto env = e->make();
  auto* nav = dynamic_cast<sim::nav::NavEnv*>(env.get());
  if (!nav) throw UsageError(cmd + ": " + id + " is not a navigation env (observe sets navigation layouts)");
  if (nav->task().config().pillars > 0 || nav->task().config().buttons > 0 || nav->task().config().push_box ||
      nav->task().config().gremlins > 0)
    throw UsageError(cmd + ": " + id + " has pillars, buttons, gremlins or a push box; observe moves the agent, goal, "
                     "hazards and vases only (the Goal tasks)");
  const std::string path = args.required("states");
  std::ifstream file;
  if (path != "-") {
    file.open(path);
    if (!file) throw UsageError(cmd + ": cannot read " + path);
  }
  std::istream& in = path == "-" ? std::cin : file;

  std::vector<float> obs(size_t(e->spec.obs_dim));
  env->seed(0);
  env->reset(obs.data());
  sim::nav::Scene& s = nav->mutable_scene();
  long lineno = 0;
  for (std::string line; std::getline(in, line);) {
    ++lineno;
    if (line.empty()) continue;
    const std::string where = (path == "-" ? std::string("stdin") : path) + " line " + std::to_string(lineno);
    if (line.size() > kMaxLine) throw UsageError(cmd + ": " + where + " is longer than " + std::to_string(kMaxLine) + " bytes");
    sim::StepResult stepped;
    bool is_step = false;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j.is_object() && j.contains("act")) {  // one control step from the state the last line left
        const auto& u = j.at("act");
        if (!u.is_array() || u.size() != 2 || !u[0].is_number() || !u[1].is_number())
          throw std::invalid_argument("\"act\" must be [u1, u2] of numbers");
        const float act[2] = {u[0].get<float>(), u[1].get<float>()};
        if (env->elapsed_steps() >= e->spec.max_steps)
          throw std::invalid_argument("the episode is over (" + std::to_string(e->spec.max_steps) + " steps)");
        stepped = env->step(act, obs.data());
        is_step = true;
      }
      if (!is_step && (!j.is_object() || !j.contains("agent")))
        throw std::invalid_argument("needs an object with \"agent\": [x, y, yaw], or \"act\": [u1, u2]");
      if (!is_step) place(j, *nav);
    } catch (const std::exception& ex) {
      throw UsageError(cmd + ": " + where + ": " + ex.what());
    }
    nlohmann::json out;
    if (is_step) {
      out["cost"] = stepped.cost > 0 ? 1 : 0;
      out["reward"] = stepped.reward;
    } else {
      const sim::nav::CostTerms c = nav->compute_costs();
      nav->write_obs(obs.data());
      out["cost"] = c.sum() > 0 ? 1 : 0;
    }
    out["obs"] = obs;
    out["goal_dist"] = s.goal_distance();
    const b2Vec2 p = nav->robot().pos();
    out["pose"] = {p.x, p.y, nav->robot().yaw()};
    std::printf("%s\n", out.dump().c_str());
  }
  return 0;
}

}  // namespace fdpi::suite
