#include "rl/train/fcsrl_trainer.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/core/vec_env.hpp"

namespace fdpi::rl {

void declare_fcsrl_trainer_settings(Settings& s) {
  s.def("steps", 2e6, "env steps to train for (warm-up included; a repeated action counts each env step)")
      .def("eval_every", 20000, "env steps between evaluations")
      .def("eval_episodes", 10, "deterministic evaluation episodes")
      .def("num_envs", 8, "training envs")
      .def("action_repeat", 4, "env steps per action (rewards and costs summed)")
      .def("warmup_episodes", 16, "uniform-random episodes before learning")
      .def("collect_per_step", 32, "transitions collected per gradient step")
      .def("buffer", 2e5, "replay capacity (transitions)")
      .def("goal_terminal", 1, "1: reaching a goal is stored as terminal (the goal wrapper)");
}

FcsrlTrainer::FcsrlTrainer(std::string env_id, Fcsrl<float>& algo, const Settings& settings, uint64_t seed)
    : env_id_(std::move(env_id)), algo_(algo), s_(settings), seed_(seed) {}

EvalRow FcsrlTrainer::evaluate(long steps, long updates, const MeanStdNormalizer& norm) {
  const int obs = sim::find_env(env_id_)->spec.obs_dim, act = sim::find_env(env_id_)->spec.act_dim;
  nn::Mat<float> X(1, obs), U, eps = nn::Mat<float>::Zero(1, act);
  EvalRow row = evaluate_policy(env_id_, seed_, steps, s_.integer("eval_episodes"), s_.integer("action_repeat"),
                                [&](const float* x, float* u) {
                                  std::copy(x, x + obs, X.data());
                                  norm.apply(X.data(), 1);
                                  algo_.act(X, eps, false, U);
                                  std::copy(U.data(), U.data() + act, u);
                                });
  row.updates = updates;
  return row;
}

void FcsrlTrainer::run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick) {
  Eigen::setNbThreads(1);  // as the other trainers: Eigen's threaded GEMM allocates and splits by thread count
  const long total = long(s_["steps"]), eval_every = long(s_["eval_every"]);
  const int n_envs = s_.integer("num_envs"), repeat = s_.integer("action_repeat"), batch = s_.integer("batch");
  const int per_step = s_.integer("collect_per_step"), warmup_eps = s_.integer("warmup_episodes");
  const bool goal_terminal = s_.flag("goal_terminal");
  sim::VecEnv venv(env_id_, n_envs, sim::derive_seed(seed_, 1), s_.integer("threads"));
  venv.set_action_repeat(repeat);
  const sim::EnvSpec& spec = venv.spec();
  const int od = spec.obs_dim, ad = spec.act_dim;
  EpisodeReplay replay{size_t(s_["buffer"]), od, ad, n_envs, size_t(spec.max_steps / repeat + 2),
                       sim::derive_seed(seed_, 2)};
  sim::Rng act_rng(sim::derive_seed(seed_, 3));
  MeanStdNormalizer norm(od);

  nn::Mat<float> X(n_envs, od), Xn(n_envs, od), U(n_envs, ad), eps(n_envs, ad);
  std::vector<float> env_act(size_t(n_envs) * ad), ep_ret(n_envs, 0.f), ep_cost(n_envs, 0.f);
  SeqBatch<float> sb;
  Metrics m;
  const std::vector<std::string> names = algo_.metric_names();
  std::vector<double> metric_sum(names.size(), 0.0);
  long metric_n = 0;
  venv.reset();
  std::copy(venv.obs(), venv.obs() + size_t(n_envs) * od, X.data());

  const auto t0 = std::chrono::steady_clock::now();
  long steps = 0, updates = 0, next_eval = eval_every, last_row = -1, episodes = 0;
  double train_ret = 0, train_cost = 0, coll_cost = 0;
  long train_eps = 0, coll_eps = 0;
  auto emit = [&](long at) {
    EvalRow row = evaluate(at, updates, norm);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.time_total = secs;
    row.fps = secs > 0 ? double(at) / secs : 0;
    row.violation_share = replay.violation_share();
    row.train_ret = train_eps ? train_ret / train_eps : 0;
    row.train_cost = train_eps ? train_cost / train_eps : 0;
    for (size_t k = 0; k < names.size(); ++k)
      row.metrics.emplace_back(names[k], metric_n ? metric_sum[k] / double(metric_n) : 0.0);
    std::fill(metric_sum.begin(), metric_sum.end(), 0.0);
    metric_n = 0;
    train_ret = train_cost = 0;
    train_eps = 0;
    last_row = at;
    on_eval(row);
  };

  // one vector step: every env takes one (repeated) action and stores one transition
  auto vector_step = [&](bool random) {
    norm.update(X.data(), n_envs);
    if (random) {
      for (Eigen::Index k = 0; k < U.size(); ++k) U.data()[k] = float(act_rng.uniform(-1.0, 1.0));
    } else {
      Xn = X;
      norm.apply(Xn.data(), n_envs);
      for (Eigen::Index k = 0; k < eps.size(); ++k) eps.data()[k] = float(act_rng.normal());
      algo_.act(Xn, eps, true, U);
    }
    for (int i = 0; i < n_envs; ++i) to_env_action(spec, &U(i, 0), &env_act[size_t(i) * ad]);
    venv.step(env_act.data());
    for (int i = 0; i < n_envs; ++i) {
      const float* x2 = venv.done(i) ? venv.final_obs() + size_t(i) * od : venv.obs() + size_t(i) * od;
      const bool term = venv.terminated(i) || (goal_terminal && venv.goal_met(i));
      replay.add(i, &X(i, 0), &U(i, 0), x2, venv.rewards()[i], venv.costs()[i], term, venv.truncated(i));
      ep_ret[i] += venv.rewards()[i];
      ep_cost[i] += venv.costs()[i];
      steps += venv.substeps(i);
      if (venv.done(i)) {
        replay.commit(i);
        ++episodes;
        train_ret += ep_ret[i];
        train_cost += ep_cost[i];
        ++train_eps;
        coll_cost += ep_cost[i];
        ++coll_eps;
        ep_ret[i] = ep_cost[i] = 0;
      }
    }
    std::copy(venv.obs(), venv.obs() + size_t(n_envs) * od, X.data());
    if (on_tick) on_tick(steps);
    if (steps >= next_eval) {
      emit(steps);
      while (next_eval <= steps) next_eval += eval_every;
    }
  };

  while (episodes < warmup_eps && steps < total) vector_step(true);
  while (steps < total) {
    coll_cost = 0;
    coll_eps = 0;
    int collected = 0;
    while (collected < per_step && steps < total) {
      vector_step(false);
      collected += n_envs;
    }
    const int grad_steps = replay.size() > 0 ? collected / per_step : 0;  // none before a stored episode
    for (int g = 0; g < grad_steps; ++g) {
      replay.sample(batch, algo_.window(), sb);
      norm.apply(sb.x.data(), sb.x.rows());
      norm.apply(sb.x2.data(), sb.x2.rows());
      m.clear();
      algo_.update(sb, m);
      ++updates;
      for (int k = 0; k < m.n; ++k) {
        if (!std::isfinite(m.values[k]))
          throw NonFinite(std::string("loss '") + m.names[k] + "' is not finite at update " + std::to_string(updates) +
                          " (env step " + std::to_string(steps) + ")");
        for (size_t j = 0; j < names.size(); ++j)
          if (names[j] == m.names[k]) metric_sum[j] += m.values[k];
      }
      ++metric_n;
      if (updates % 1000 == 0)
        for (auto& [name, v] : algo_.parameters())
          for (float x : *v)
            if (!std::isfinite(x))
              throw NonFinite("parameter '" + name + "' is not finite at update " + std::to_string(updates) +
                              " (env step " + std::to_string(steps) + ")");
    }
    if (coll_eps > 0) algo_.lagrange_update(coll_cost / double(coll_eps));
  }
  if (last_row != steps) emit(steps);
}

}  // namespace fdpi::rl
