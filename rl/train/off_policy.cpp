#include "rl/train/off_policy.hpp"

#include <Eigen/Core>
#include <chrono>
#include <algorithm>
#include <cmath>

#include "sim/core/registry.hpp"
#include "sim/core/rng.hpp"
#include "sim/core/vec_env.hpp"

namespace fdpi::rl {

void declare_trainer_settings(Settings& s) {
  s.def("steps", 2e6, "env samples to train for")
      .def("warmup", 10000, "uniform-random samples before the first update")
      .def("eval_every", 20000, "samples between evaluations")
      .def("eval_episodes", 10, "deterministic episodes per evaluation")
      .def("num_envs", 2, "training envs (one vector step per iteration)")
      .def("buffer", 2e6, "replay capacity")
      .def("reward_scale", 1.0, "training reward scale (0.01 on velocity tasks except Swimmer)")
      .def("fea_window", 1000, "FDPI: updates in the feasible-ratio window")
      .def("dual_threshold", 0.95, "FDPI: dual activation threshold d")
      .def("is_beta", 0.5, "FDPI: decay β of the cumulative log importance weights")
      .def("is_clip", 10.0, "FDPI: per-step ratio clip [1/c, c]");
}

OffPolicyTrainer::OffPolicyTrainer(std::string env_id, OffPolicyAlgorithm<float>& algo, const Settings& settings,
                                   uint64_t seed)
    : env_id_(std::move(env_id)), algo_(algo), s_(settings), seed_(seed) {}

void to_env_action(const sim::EnvSpec& spec, const float* u, float* a) {
  for (int j = 0; j < spec.act_dim; ++j) a[j] = spec.act_low[j] + (u[j] + 1.f) * 0.5f * (spec.act_high[j] - spec.act_low[j]);
}

EvalRow evaluate_policy(const std::string& env_id, uint64_t seed, long steps, int episodes, int repeat,
                        const std::function<void(const float* obs, float* u)>& policy) {
  EvalRow row;
  row.steps = steps;
  auto env = sim::make_env(env_id);
  const sim::EnvSpec& spec = env->spec();
  env->seed(sim::derive_seed(seed, 1000003 + uint64_t(steps)));
  std::vector<float> x(spec.obs_dim), u(spec.act_dim), a(spec.act_dim);
  for (int ep = 0; ep < episodes; ++ep) {
    env->reset(x.data());
    double ret = 0, cost = 0;
    int len = 0;
    for (bool done = false; !done;) {
      policy(x.data(), u.data());
      to_env_action(spec, u.data(), a.data());
      for (int k = 0; k < repeat && !done; ++k) {
        const sim::StepResult r = env->step(a.data(), x.data());
        ret += r.reward;  // raw reward and cost (spec §1: no training wrappers here)
        cost += r.cost;
        ++len;
        done = r.terminated || r.truncated;
      }
    }
    row.ep_ret += ret / episodes;
    row.ep_cost += cost / episodes;
    row.ep_len += double(len) / episodes;
  }
  return row;
}

EvalRow OffPolicyTrainer::evaluate(long steps, long updates) {
  const int obs = sim::find_env(env_id_)->spec.obs_dim, act = sim::find_env(env_id_)->spec.act_dim;
  nn::Mat<float> X(1, obs), U, eps = nn::Mat<float>::Zero(1, act);
  EvalRow row = evaluate_policy(env_id_, seed_, steps, s_.integer("eval_episodes"), 1, [&](const float* x, float* u) {
    std::copy(x, x + obs, X.data());
    algo_.act(X, eps, true, U);
    std::copy(U.data(), U.data() + act, u);
  });
  row.updates = updates;
  return row;
}

void OffPolicyTrainer::run(const std::function<void(const EvalRow&)>& on_eval,
                           const std::function<void(long)>& on_tick) {
  // updates run Eigen single-threaded: its threaded GEMM allocates per product and splits
  // the work by thread count (results would depend on it)
  Eigen::setNbThreads(1);
  const long total = long(s_["steps"]), warmup = long(s_["warmup"]), eval_every = long(s_["eval_every"]);
  const int n_envs = s_.integer("num_envs"), batch = s_.integer("batch");
  const float reward_scale = float(s_["reward_scale"]);
  sim::VecEnv venv(env_id_, n_envs, sim::derive_seed(seed_, 1), s_.integer("threads"));
  const sim::EnvSpec& spec = venv.spec();
  const int od = spec.obs_dim, ad = spec.act_dim;
  ReplayBuffer buffer{size_t(s_["buffer"]), od, ad, sim::derive_seed(seed_, 2)};
  sim::Rng act_rng(sim::derive_seed(seed_, 3));
  const bool dual_algo = algo_.has_dual();
  DualSwitch dual{size_t(s_["fea_window"]), s_["dual_threshold"]};
  std::vector<LogWeight> lw(n_envs);
  for (auto& w : lw) {
    w.beta = s_["is_beta"];
    w.hi = std::log(s_["is_clip"]);
    w.lo = -w.hi;
  }

  nn::Mat<float> X(n_envs, od), U(n_envs, ad), Ud(n_envs, ad), eps(n_envs, ad);
  std::vector<float> ratio_p(n_envs), ratio_d(n_envs), act(size_t(n_envs) * ad), env_act(act.size());
  Batch<float> b;
  Metrics m;
  // running sums of the update metrics, aligned with the algorithm's metric order
  const std::vector<std::string> metric_names = algo_.metric_names();
  std::vector<double> metric_sum(metric_names.size(), 0.0);
  long metric_n = 0;
  venv.reset();
  std::copy(venv.obs(), venv.obs() + size_t(n_envs) * od, X.data());

  const auto t0 = std::chrono::steady_clock::now();
  long steps = 0, updates = 0, next_eval = eval_every, dual_steps = 0, iters = 0, last_row = -1;
  double fea_sum = 0, train_ret = 0, train_cost = 0;
  long fea_n = 0, train_eps = 0;
  std::vector<double> ep_ret(n_envs, 0), ep_cost(n_envs, 0);
  auto emit = [&](long at) {
    EvalRow row = evaluate(at, updates);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    row.time_total = secs;
    row.fps = secs > 0 ? double(at) / secs : 0;
    row.feasible_ratio = fea_n ? fea_sum / fea_n : 0;
    row.dual_active = iters ? double(dual_steps) / double(iters) : 0;
    row.violation_share = buffer.violation_share();
    row.train_ret = train_eps ? train_ret / train_eps : 0;
    row.train_cost = train_eps ? train_cost / train_eps : 0;
    for (size_t k = 0; k < metric_names.size(); ++k)
      row.metrics.emplace_back(metric_names[k], metric_n ? metric_sum[k] / double(metric_n) : 0.0);
    std::fill(metric_sum.begin(), metric_sum.end(), 0.0);
    metric_n = 0;
    last_row = at;
    fea_sum = 0;
    fea_n = 0;
    dual_steps = iters = 0;
    train_ret = train_cost = 0;
    train_eps = 0;
    on_eval(row);
  };

  while (steps < total) {
    // act: uniform random during warm-up, then the primal (and dual) policies
    const bool learning = steps >= warmup;
    const bool dual_on = learning && dual_algo && dual.active();
    if (!learning) {
      for (float& x : act) x = float(act_rng.uniform(-1.0, 1.0));
    } else {
      for (Eigen::Index i = 0; i < eps.size(); ++i) eps.data()[i] = float(act_rng.normal());
      if (dual_on) {
        algo_.act_pair(X, eps, U, Ud, ratio_p.data(), ratio_d.data());
        U.row(n_envs - 1) = Ud.row(n_envs - 1);  // the last env acts with π_d
      } else {
        algo_.act(X, eps, false, U);
      }
      std::copy(U.data(), U.data() + U.size(), act.data());
    }
    ++iters;
    dual_steps += dual_on;
    // env actions: [−1, 1] rescaled to the env's bounds (the buffer keeps u)
    for (int i = 0; i < n_envs; ++i) to_env_action(spec, &act[size_t(i) * ad], &env_act[size_t(i) * ad]);
    venv.step(env_act.data());

    for (int i = 0; i < n_envs; ++i) {
      const float* x2 = venv.done(i) ? venv.final_obs() + size_t(i) * od : venv.obs() + size_t(i) * od;
      const float c = venv.costs()[i] > 0 ? 1.f : 0.f;  // binary training cost
      // stored weights: primal env carries L_p, the dual env L_d (spec §16); while the dual
      // policy is off every env acts with π_p and all log-weights are 0
      const bool is_dual_env = dual_algo && i == n_envs - 1;
      if (!dual_on) lw[i].reset();
      const float lp = is_dual_env ? 0.f : lw[i].stored(), ld = is_dual_env ? lw[i].stored() : 0.f;
      buffer.add(&X(i, 0), &act[size_t(i) * ad], x2, venv.rewards()[i] * reward_scale, c, venv.terminated(i), lp,
                 ld, dual_on && is_dual_env);
      if (dual_on) lw[i].advance(is_dual_env ? ratio_d[i] : ratio_p[i]);
      ep_ret[i] += venv.rewards()[i];
      ep_cost[i] += venv.costs()[i];
      if (venv.done(i)) {
        lw[i].reset();
        train_ret += ep_ret[i];
        train_cost += ep_cost[i];
        ++train_eps;
        ep_ret[i] = ep_cost[i] = 0;
      }
    }
    std::copy(venv.obs(), venv.obs() + size_t(n_envs) * od, X.data());
    steps += n_envs;

    // one update per iteration after the warm-up
    if (steps > warmup && long(buffer.size()) >= batch) {
      buffer.sample(batch, b);
      m.clear();
      algo_.update(b, m);
      ++updates;
      for (int k = 0; k < m.n; ++k) {
        if (!std::isfinite(m.values[k]))
          throw NonFinite(std::string("loss '") + m.names[k] + "' is not finite at update " + std::to_string(updates) +
                          " (env step " + std::to_string(steps) + ")");
        for (size_t j = 0; j < metric_names.size(); ++j)
          if (metric_names[j] == m.names[k]) metric_sum[j] += m.values[k];
      }
      ++metric_n;
      const double fr = algo_.feasible_ratio();
      dual.push(fr);
      fea_sum += fr;
      ++fea_n;
      if (updates % 1000 == 0) {
        try {
          check_finite(algo_);
        } catch (const NonFinite& e) {
          throw NonFinite(std::string(e.what()) + " at update " + std::to_string(updates) + " (env step " +
                          std::to_string(steps) + ")");
        }
      }
    }
    if (on_tick) on_tick(steps);
    if (steps >= next_eval) {
      emit(steps);
      next_eval += eval_every;
    }
  }
  if (last_row != steps) emit(steps);  // a final row when the last one was not on the grid
}

}  // namespace fdpi::rl
