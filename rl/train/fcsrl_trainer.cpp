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
  s.def("steps", 2e6, "env steps to train for (warm-up included; a repeated action counts each env step)", integer(1, 1e10))
      .def("eval_every", 20000, "env steps between evaluations", integer(1, 1e10))
      .def("eval_episodes", 10, "deterministic evaluation episodes", integer(1, 1e5))
      .def("num_envs", 8, "training envs", integer(1, 1024))
      .def("action_repeat", 4, "env steps per action (rewards and costs summed)", integer(1, 1000))
      .def("warmup_episodes", 16, "uniform-random episodes before learning", integer(0, 1e6))
      .def("collect_per_step", 32, "transitions collected per gradient step", integer(1, 1e6))
      .def("buffer", 2e5, "replay capacity (transitions)", integer(1, 1e9))
      .def("goal_terminal", 1, "1: reaching a goal is stored as terminal (the goal wrapper)", flag());
}

FcsrlTrainer::FcsrlTrainer(std::string env_id, Fcsrl<float>& algo, const Settings& settings, uint64_t seed)
    : env_id_(std::move(env_id)), algo_(algo), s_(settings), seed_(seed),
      venv_(env_id_, s_.integer("num_envs"), sim::derive_seed(seed_, 1), s_.integer("threads")),
      n_envs_(s_.integer("num_envs")), od_(venv_.spec().obs_dim), ad_(venv_.spec().act_dim),
      replay_{size_t(s_["buffer"]), od_, ad_, n_envs_,
              size_t(venv_.spec().max_steps / s_.integer("action_repeat") + 2), sim::derive_seed(seed_, 2)},
      act_rng_(sim::derive_seed(seed_, 3)), norm_(od_), X_(n_envs_, od_), ep_ret_(n_envs_, 0.f),
      ep_cost_(n_envs_, 0.f), metric_sum_(algo_.metric_names().size(), 0.0), next_eval_(long(s_["eval_every"])) {
  venv_.set_action_repeat(s_.integer("action_repeat"));
  venv_.reset();
  std::copy(venv_.obs(), venv_.obs() + size_t(n_envs_) * od_, X_.data());
}

void FcsrlTrainer::persist(sim::StateIO& io) {
  algo_.persist(io);
  venv_.persist(io);
  replay_.persist(io);
  io.val("act_rng", act_rng_);
  norm_.persist(io);
  io.dense("obs", X_);
  io.vec("ep_ret", ep_ret_);
  io.vec("ep_cost", ep_cost_);
  io.vec("metric_sum", metric_sum_);
  long counters[9] = {metric_n_, steps_, updates_, next_eval_, last_row_, episodes_, train_eps_, coll_eps_, 0};
  double sums[4] = {train_ret_, train_cost_, coll_cost_, 0};
  if (!io.loading()) sums[3] = elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  int where[3] = {warming_, collecting_, collected_};
  io.val("counters", counters);
  io.val("sums", sums);
  io.val("where", where);
  if (!io.loading()) return;
  metric_n_ = counters[0], steps_ = counters[1], updates_ = counters[2], next_eval_ = counters[3];
  last_row_ = counters[4], episodes_ = counters[5], train_eps_ = counters[6], coll_eps_ = counters[7];
  train_ret_ = sums[0], train_cost_ = sums[1], coll_cost_ = sums[2], elapsed_ = sums[3];
  warming_ = where[0], collecting_ = where[1], collected_ = where[2];
}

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

bool FcsrlTrainer::run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick,
                       const SafePoint& pause) {
  Eigen::setNbThreads(1);  // as the other trainers: Eigen's threaded GEMM allocates and splits by thread count
  const long total = long(s_["steps"]), eval_every = long(s_["eval_every"]);
  const int n_envs = n_envs_, batch = s_.integer("batch");
  const int per_step = s_.integer("collect_per_step"), warmup_eps = s_.integer("warmup_episodes");
  const bool goal_terminal = s_.flag("goal_terminal");
  const sim::EnvSpec& spec = venv_.spec();
  const int od = od_, ad = ad_;
  t0_ = std::chrono::steady_clock::now();

  nn::Mat<float> Xn(n_envs, od), U(n_envs, ad), eps(n_envs, ad);
  std::vector<float> env_act(size_t(n_envs) * ad);
  SeqBatch<float> sb;
  Metrics m;
  const std::vector<std::string> names = algo_.metric_names();
  auto& X = X_;

  auto emit = [&](long at) {
    EvalRow row = evaluate(at, updates_, norm_);
    const double secs = elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    row.time_total = secs;
    row.fps = secs > 0 ? double(at) / secs : 0;
    row.violation_share = replay_.violation_share();
    row.train_ret = train_eps_ ? train_ret_ / train_eps_ : 0;
    row.train_cost = train_eps_ ? train_cost_ / train_eps_ : 0;
    for (size_t k = 0; k < names.size(); ++k)
      row.metrics.emplace_back(names[k], metric_n_ ? metric_sum_[k] / double(metric_n_) : 0.0);
    std::fill(metric_sum_.begin(), metric_sum_.end(), 0.0);
    metric_n_ = 0;
    train_ret_ = train_cost_ = 0;
    train_eps_ = 0;
    last_row_ = at;
    if (on_eval) on_eval(row);
  };

  // one vector step: every env takes one (repeated) action and stores one transition;
  // returns whether a progress row was emitted
  auto vector_step = [&](bool random) {
    norm_.update(X.data(), n_envs);
    if (random) {
      for (Eigen::Index k = 0; k < U.size(); ++k) U.data()[k] = float(act_rng_.uniform(-1.0, 1.0));
    } else {
      Xn = X;
      norm_.apply(Xn.data(), n_envs);
      for (Eigen::Index k = 0; k < eps.size(); ++k) eps.data()[k] = float(act_rng_.normal());
      algo_.act(Xn, eps, true, U);
    }
    for (int i = 0; i < n_envs; ++i) to_env_action(spec, &U(i, 0), &env_act[size_t(i) * ad]);
    venv_.step(env_act.data());
    for (int i = 0; i < n_envs; ++i) {
      const float* x2 = venv_.done(i) ? venv_.final_obs() + size_t(i) * od : venv_.obs() + size_t(i) * od;
      const bool term = venv_.terminated(i) || (goal_terminal && venv_.goal_met(i));
      replay_.add(i, &X(i, 0), &U(i, 0), x2, venv_.rewards()[i], venv_.costs()[i], term, venv_.truncated(i));
      ep_ret_[i] += venv_.rewards()[i];
      ep_cost_[i] += venv_.costs()[i];
      steps_ += venv_.substeps(i);
      if (venv_.done(i)) {
        replay_.commit(i);
        ++episodes_;
        train_ret_ += ep_ret_[i];
        train_cost_ += ep_cost_[i];
        ++train_eps_;
        coll_cost_ += ep_cost_[i];
        ++coll_eps_;
        ep_ret_[i] = ep_cost_[i] = 0;
      }
    }
    std::copy(venv_.obs(), venv_.obs() + size_t(n_envs) * od, X.data());
    if (on_tick) on_tick(steps_);
    if (steps_ >= next_eval_) {
      emit(steps_);
      while (next_eval_ <= steps_) next_eval_ += eval_every;
      return true;
    }
    return false;
  };

  // the loop as a state machine (warm-up, collecting, gradient phase), so that it can stop
  // at any safe point and continue from a checkpoint exactly where it was
  for (;;) {
    bool evaluated = false;
    if (warming_) {
      if (episodes_ < warmup_eps && steps_ < total) {
        evaluated = vector_step(true);
        if (pause && pause(evaluated)) return false;
        continue;
      }
      warming_ = 0;
    }
    if (!collecting_) {
      if (steps_ >= total) break;
      coll_cost_ = 0;
      coll_eps_ = 0;
      collected_ = 0;
      collecting_ = 1;
    }
    if (collected_ < per_step && steps_ < total) {
      evaluated = vector_step(false);
      collected_ += n_envs;
      if (pause && pause(evaluated)) return false;
      continue;
    }
    const int grad_steps = replay_.size() > 0 ? collected_ / per_step : 0;  // none before a stored episode
    for (int g = 0; g < grad_steps; ++g) {
      replay_.sample(batch, algo_.window(), sb);
      norm_.apply(sb.x.data(), sb.x.rows());
      norm_.apply(sb.x2.data(), sb.x2.rows());
      m.clear();
      algo_.update(sb, m);
      ++updates_;
      for (int k = 0; k < m.n; ++k) {
        if (!std::isfinite(m.values[k]))
          throw NonFinite(std::string("loss '") + m.names[k] + "' is not finite at update " + std::to_string(updates_) +
                          " (env step " + std::to_string(steps_) + ")");
        for (size_t j = 0; j < names.size(); ++j)
          if (names[j] == m.names[k]) metric_sum_[j] += m.values[k];
      }
      ++metric_n_;
      if (updates_ % 1000 == 0)
        for (auto& [name, v] : algo_.parameters())
          for (float x : *v)
            if (!std::isfinite(x))
              throw NonFinite("parameter '" + name + "' is not finite at update " + std::to_string(updates_) +
                              " (env step " + std::to_string(steps_) + ")");
    }
    if (coll_eps_ > 0) algo_.lagrange_update(coll_cost_ / double(coll_eps_));
    collecting_ = 0;
    if (steps_ < total && pause && pause(false)) return false;
  }
  if (last_row_ != steps_) emit(steps_);
  return true;
}

}  // namespace fdpi::rl
