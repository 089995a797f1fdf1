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
  s.def("steps", 2e6, "env samples to train for", integer(1, 1e10))
      .def("warmup", 10000, "uniform-random samples before the first update", integer(0, 1e10))
      .def("eval_every", 20000, "samples between evaluations", integer(1, 1e10))
      .def("eval_episodes", 10, "deterministic episodes per evaluation", integer(1, 1e5))
      .def("num_envs", 2, "training envs (one vector step per iteration)", integer(1, 1024))
      .def("buffer", 2e6, "replay capacity", integer(1, 1e9))
      .def("reward_scale", 1.0, "training reward scale (0.01 on velocity tasks except Swimmer)", positive(1e38))
      .def("fea_window", 1000, "FDPI: updates in the feasible-ratio window", integer(1, 1e8))
      .def("dual_threshold", 0.95, "FDPI: dual activation threshold d", real(-1, 1))
      .def("is_beta", 0.5, "FDPI: decay β of the cumulative log importance weights", real(0, 1))
      .def("far_closeness", 0.5,
           "freeze diagnostics: a state is far from hazards when every hazard centre is more than 3·(1 − this) m "
           "away, as its hazard bins tell (the stock lidar's closeness; 0.5: 1.5 m)",
           real(0, 1))
      .def("is_clip", 10.0, "FDPI: per-step ratio clip [1/c, c]", real(1, 1e6));
}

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
  SpeedTally speed;
  for (int ep = 0; ep < episodes; ++ep) {
    env->reset(x.data());
    double ret = 0, cost = 0;
    int len = 0;
    for (bool done = false; !done;) {
      policy(x.data(), u.data());
      to_env_action(spec, u.data(), a.data());
      for (int k = 0; k < repeat && !done; ++k) {
        const sim::StepResult r = env->step(a.data(), x.data());
        speed.add(env->speed());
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
  row.speed = speed.mean();
  row.still_share = speed.still_share();
  return row;
}

OffPolicyTrainer::OffPolicyTrainer(std::string env_id, OffPolicyAlgorithm<float>& algo, const Settings& settings,
                                   uint64_t seed)
    : env_id_(std::move(env_id)), algo_(algo), s_(settings), seed_(seed),
      venv_(env_id_, s_.integer("num_envs"), sim::derive_seed(seed_, 1), s_.integer("threads")),
      n_envs_(s_.integer("num_envs")), od_(venv_.spec().obs_dim), ad_(venv_.spec().act_dim),
      buffer_{size_t(s_["buffer"]), od_, ad_, sim::derive_seed(seed_, 2)}, act_rng_(sim::derive_seed(seed_, 3)),
      dual_{size_t(s_["fea_window"]), s_["dual_threshold"]}, lw_(n_envs_), X_(n_envs_, od_),
      metric_names_(algo_.metric_names()), metric_sum_(metric_names_.size(), 0.0), ep_ret_(n_envs_, 0),
      ep_cost_(n_envs_, 0), next_eval_(long(s_["eval_every"])), U_(n_envs_, ad_), Ud_(n_envs_, ad_),
      eps_(n_envs_, ad_), ratio_p_(n_envs_), ratio_d_(n_envs_), act_(size_t(n_envs_) * ad_), env_act_(act_.size()) {
  for (auto& w : lw_) {
    w.beta = s_["is_beta"];
    w.hi = std::log(s_["is_clip"]);
    w.lo = -w.hi;
  }
  venv_.reset();
  std::copy(venv_.obs(), venv_.obs() + size_t(n_envs_) * od_, X_.data());
}

void OffPolicyTrainer::persist(sim::StateIO& io) {
  algo_.persist(io);
  venv_.persist(io);
  buffer_.persist(io);
  io.val("act_rng", act_rng_);
  dual_.persist(io);
  for (auto& w : lw_) io.val("log_weight", w.value);
  io.dense("obs", X_);
  io.vec("metric_sum", metric_sum_);
  io.vec("ep_ret", ep_ret_);
  io.vec("ep_cost", ep_cost_);
  long counters[11] = {metric_n_, steps_, updates_, next_eval_, dual_steps_, iters_, last_row_, fea_n_, train_eps_, 0, 0};
  double sums[4] = {fea_sum_, train_ret_, train_cost_, 0};
  if (!io.loading()) sums[3] = elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  io.val("counters", counters);
  io.val("sums", sums);
  if (!io.loading()) return;
  metric_n_ = counters[0], steps_ = counters[1], updates_ = counters[2], next_eval_ = counters[3];
  dual_steps_ = counters[4], iters_ = counters[5], last_row_ = counters[6], fea_n_ = counters[7], train_eps_ = counters[8];
  fea_sum_ = sums[0], train_ret_ = sums[1], train_cost_ = sums[2], elapsed_ = sums[3];
}

Resimulator OffPolicyTrainer::resimulator() {
  return [this](uint64_t n, const char* compact, const std::function<void(uint64_t, const char*)>& out) {
    const int n_envs = n_envs_, od = od_, ad = ad_;
    const float reward_scale = float(s_["reward_scale"]);
    sim::VecEnv venv(env_id_, n_envs, sim::derive_seed(seed_, 1), s_.integer("threads"));
    venv.reset();
    const sim::EnvSpec& spec = venv.spec();
    // a ring of one vector step packs the records exactly as the trainer's buffer does
    ReplayBuffer step_records(size_t(n_envs), od, ad, 0);
    const size_t cb = step_records.compact_bytes();
    std::vector<float> x(venv.obs(), venv.obs() + size_t(n_envs) * od), u(size_t(n_envs) * ad), a(u.size());
    std::vector<float> lp(n_envs), ld(n_envs);
    std::vector<uint8_t> dual(n_envs);
    std::vector<char> rec(step_records.record_bytes());
    if (n % uint64_t(n_envs) != 0)
      throw sim::StateError("the actions log holds " + std::to_string(n) + " writes, not a whole number of vector "
                            "steps of " + std::to_string(n_envs) + " envs");
    for (uint64_t g = 0; g < n; g += uint64_t(n_envs)) {
      for (int i = 0; i < n_envs; ++i) {
        RecordReader r{compact + (g + uint64_t(i)) * cb};
        r.get(&u[size_t(i) * ad], ad);
        r.get(&lp[i], 1);
        r.get(&ld[i], 1);
        r.get(&dual[i], 1);
        to_env_action(spec, &u[size_t(i) * ad], &a[size_t(i) * ad]);
      }
      venv.step(a.data());
      for (int i = 0; i < n_envs; ++i) {
        const float* x2 = venv.done(i) ? venv.final_obs() + size_t(i) * od : venv.obs() + size_t(i) * od;
        const float c = venv.costs()[i] > 0 ? 1.f : 0.f;
        step_records.add(&x[size_t(i) * od], &u[size_t(i) * ad], x2, venv.rewards()[i] * reward_scale, c,
                         venv.terminated(i), lp[i], ld[i], dual[i] != 0);
        step_records.pack(size_t(i), rec.data());
        out(g + uint64_t(i), rec.data());
      }
      std::copy(venv.obs(), venv.obs() + size_t(n_envs) * od, x.begin());
    }
  };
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

void OffPolicyTrainer::emit(long at, const std::function<void(const EvalRow&)>& on_eval) {
  EvalRow row = evaluate(at, updates_);
  const double secs = elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  row.time_total = secs;
  row.fps = secs > 0 ? double(at) / secs : 0;
  row.feasible_ratio = fea_n_ ? fea_sum_ / fea_n_ : 0;
  row.dual_active = iters_ ? double(dual_steps_) / double(iters_) : 0;
  row.violation_share = buffer_.violation_share();
  row.train_ret = train_eps_ ? train_ret_ / train_eps_ : 0;
  row.train_cost = train_eps_ ? train_cost_ / train_eps_ : 0;
  for (size_t k = 0; k < metric_names_.size(); ++k)
    row.metrics.emplace_back(metric_names_[k], metric_n_ ? metric_sum_[k] / double(metric_n_) : 0.0);
  std::fill(metric_sum_.begin(), metric_sum_.end(), 0.0);
  metric_n_ = 0;
  last_row_ = at;
  fea_sum_ = 0;
  fea_n_ = 0;
  dual_steps_ = iters_ = 0;
  train_ret_ = train_cost_ = 0;
  train_eps_ = 0;
  if (on_eval) on_eval(row);
}

// rows whose state is cost-free and far from every hazard: every hazard bin below `below`
void mark_far(Batch<float>& b, const std::vector<int>& hazard_obs, float below) {
  for (int i = 0; i < b.size(); ++i) {
    bool far = b.c(i) == 0;
    for (int j : hazard_obs) far = far && b.x(i, j) < below;
    b.far(i) = far ? 1.f : 0.f;
  }
}

bool OffPolicyTrainer::run(const std::function<void(const EvalRow&)>& on_eval, const std::function<void(long)>& on_tick,
                           const SafePoint& pause) {
  // updates run Eigen single-threaded: its threaded GEMM allocates per product and splits
  // the work by thread count (results would depend on it)
  Eigen::setNbThreads(1);
  const long total = long(s_["steps"]), warmup = long(s_["warmup"]), eval_every = long(s_["eval_every"]);
  const int n_envs = n_envs_, batch = s_.integer("batch"), od = od_, ad = ad_;
  const sim::EnvSpec& spec = venv_.spec();
  // far from hazards: every hazard centre beyond 3·(1 − far_closeness) m, in the env's own reading
  const float reward_scale = float(s_["reward_scale"]);
  const float far_below = float(sim::hazard_reading_at(spec.hazard_reading, 3.0 * (1.0 - double(s_["far_closeness"]))));
  const bool dual_algo = algo_.has_dual();
  t0_ = std::chrono::steady_clock::now();
  auto& X = X_;
  auto& U = U_;
  auto& eps = eps_;
  auto& act = act_;

  while (steps_ < total) {
    // act: uniform random during warm-up, then the primal (and dual) policies
    const bool learning = steps_ >= warmup;
    const bool dual_on = learning && dual_algo && dual_.active();
    if (!learning) {
      for (float& x : act) x = float(act_rng_.uniform(-1.0, 1.0));
    } else {
      for (Eigen::Index i = 0; i < eps.size(); ++i) eps.data()[i] = float(act_rng_.normal());
      if (dual_on) {
        algo_.act_pair(X, eps, U, Ud_, ratio_p_.data(), ratio_d_.data());
        U.row(n_envs - 1) = Ud_.row(n_envs - 1);  // the last env acts with π_d
      } else {
        algo_.act(X, eps, false, U);
      }
      std::copy(U.data(), U.data() + U.size(), act.data());
    }
    ++iters_;
    dual_steps_ += dual_on;
    // env actions: [−1, 1] rescaled to the env's bounds (the buffer keeps u)
    for (int i = 0; i < n_envs; ++i) to_env_action(spec, &act[size_t(i) * ad], &env_act_[size_t(i) * ad]);
    venv_.step(env_act_.data());

    for (int i = 0; i < n_envs; ++i) {
      const float* x2 = venv_.done(i) ? venv_.final_obs() + size_t(i) * od : venv_.obs() + size_t(i) * od;
      const float c = venv_.costs()[i] > 0 ? 1.f : 0.f;  // binary training cost
      // stored weights: primal env carries L_p, the dual env L_d (spec §16); while the dual
      // policy is off every env acts with π_p and all log-weights are 0
      const bool is_dual_env = dual_algo && i == n_envs - 1;
      if (!dual_on) lw_[i].reset();
      const float lp = is_dual_env ? 0.f : lw_[i].stored(), ld = is_dual_env ? lw_[i].stored() : 0.f;
      buffer_.add(&X(i, 0), &act[size_t(i) * ad], x2, venv_.rewards()[i] * reward_scale, c, venv_.terminated(i), lp,
                  ld, dual_on && is_dual_env);
      if (dual_on) lw_[i].advance(is_dual_env ? ratio_d_[i] : ratio_p_[i]);
      ep_ret_[i] += venv_.rewards()[i];
      ep_cost_[i] += venv_.costs()[i];
      if (venv_.done(i)) {
        lw_[i].reset();
        train_ret_ += ep_ret_[i];
        train_cost_ += ep_cost_[i];
        ++train_eps_;
        ep_ret_[i] = ep_cost_[i] = 0;
      }
    }
    std::copy(venv_.obs(), venv_.obs() + size_t(n_envs) * od, X.data());
    steps_ += n_envs;

    // one update per iteration after the warm-up
    if (steps_ > warmup && long(buffer_.size()) >= batch) {
      buffer_.sample(batch, b_);
      mark_far(b_, spec.hazard_obs, far_below);
      m_.clear();
      algo_.update(b_, m_);
      ++updates_;
      for (int k = 0; k < m_.n; ++k) {
        if (!std::isfinite(m_.values[k]))
          throw NonFinite(std::string("loss '") + m_.names[k] + "' is not finite at update " +
                          std::to_string(updates_) + " (env step " + std::to_string(steps_) + ")");
        for (size_t j = 0; j < metric_names_.size(); ++j)
          if (metric_names_[j] == m_.names[k]) metric_sum_[j] += m_.values[k];
      }
      ++metric_n_;
      const double fr = algo_.feasible_ratio();
      dual_.push(fr);
      fea_sum_ += fr;
      ++fea_n_;
      if (updates_ % 1000 == 0) {
        try {
          check_finite(algo_);
        } catch (const NonFinite& e) {
          throw NonFinite(std::string(e.what()) + " at update " + std::to_string(updates_) + " (env step " +
                          std::to_string(steps_) + ")");
        }
      }
    }
    if (on_tick) on_tick(steps_);
    bool evaluated = false;
    if (steps_ >= next_eval_) {
      emit(steps_, on_eval);
      next_eval_ += eval_every;
      evaluated = true;
    }
    if (steps_ >= total && last_row_ != steps_) {
      emit(steps_, on_eval);  // a final row when the last one was not on the grid
      evaluated = true;
    }
    if (pause && steps_ < total && pause(evaluated)) return false;
  }
  return true;
}

}  // namespace fdpi::rl
