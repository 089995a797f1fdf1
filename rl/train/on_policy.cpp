#include "rl/train/on_policy.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "rl/train/normalizer.hpp"
#include "sim/core/registry.hpp"

namespace fdpi::rl {

OnPolicyTrainer::OnPolicyTrainer(const std::string& env_id, OnPolicyAlgorithm<float>& algo, const Settings& s,
                                 uint64_t seed)
    : env_id_(env_id), algo_(algo), s_(s), seed_(seed), env_(sim::make_env(env_id)),
      noise_(sim::derive_seed(seed_, 3)), norm_(env_->spec().obs_dim), rnorm_(1), cnorm_(1) {
  env_->seed(sim::derive_seed(seed_, 0));
  const int w = s_.has("stat_window") ? s_.integer("stat_window") : 0;
  window_.ret.assign(w, 0.0), window_.cost.assign(w, 0.0), window_.len.assign(w, 0.0);
}

void OnPolicyTrainer::Window::add(double r, double c, double l) {
  const size_t i = size_t(count++ % long(ret.size()));
  ret[i] = r, cost[i] = c, len[i] = l;
}

double OnPolicyTrainer::Window::mean(const std::vector<double>& v) const {
  const long n = std::min<long>(count, long(v.size()));
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (long i = 0; i < n; ++i) sum += v[size_t(i)];
  return sum / double(n);
}

void OnPolicyTrainer::persist(sim::StateIO& io) {
  algo_.persist(io);
  io.val("env.stream", env_->stream());  // the env restarts at every epoch: its stream is its state
  io.val("noise", noise_);
  norm_.persist(io);
  rnorm_.persist(io);
  cnorm_.persist(io);
  if (!window_.ret.empty()) {  // stat_window > 0 (a trial without it keeps its old layout)
    io.vec("window.ret", window_.ret);
    io.vec("window.cost", window_.cost);
    io.vec("window.len", window_.len);
    io.val("window.count", window_.count);
  }
  io.val("epoch", epoch_);
  io.val("steps", steps_);
  double secs = io.loading() ? 0 : elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  io.val("elapsed", secs);
  if (io.loading()) elapsed_ = secs;
}

bool OnPolicyTrainer::run(const std::function<void(const EpochRow&)>& on_epoch, const SafePoint& pause) {
  sim::Env* env = env_.get();
  const auto& spec = env->spec();
  sim::Rng& noise = noise_;
  const int per_epoch = s_.integer("steps_per_epoch");
  const long total = long(s_["steps"]);
  const int epochs = int(std::max(1L, total / per_epoch));
  const bool norm_obs = s_.flag("obs_normalize");
  RunningNormalizer &norm = norm_, &rnorm = rnorm_, &cnorm = cnorm_;
  RolloutBuffer buf(per_epoch, spec.obs_dim, spec.act_dim, s_["gamma"], s_["lam"], s_["lam_c"]);
  // per-step reward / cost normalisers (IPO's defaults; logged returns stay raw)
  const bool norm_r = s_.has("reward_normalize") && s_.flag("reward_normalize");
  const bool norm_c = s_.has("cost_normalize") && s_.flag("cost_normalize");
  RolloutBatch<float> batch;
  std::vector<float> raw(spec.obs_dim), x(spec.obs_dim), u(spec.act_dim), fin(spec.obs_dim);
  t0_ = std::chrono::steady_clock::now();
  const auto t0 = t0_;
  long& steps = steps_;
  Metrics m;
  auto observe = [&](const float* o, float* out) {
    if (norm_obs) norm.normalize(o, out);
    else std::copy(o, o + spec.obs_dim, out);
  };
  while (epoch_ < epochs) {
    const int ep = epoch_;
    // the env restarts with every epoch: no trajectory spans two
    env->reset(raw.data());
    observe(raw.data(), x.data());
    double ret = 0, cost = 0, sum_ret = 0, sum_cost = 0, sum_len = 0, sum_vr = 0, sum_vc = 0;
    SpeedTally speed;
    int len = 0, finished = 0;
    for (int t = 0; t < per_epoch; ++t) {
      double logp, vr, vc;
      algo_.act(x.data(), noise, u.data(), logp, vr, vc);
      sum_vr += vr, sum_vc += vc;
      const sim::StepResult r = env->step(u.data(), raw.data());
      speed.add(env->speed());
      float rs = r.reward, cs = r.cost;
      if (norm_r) rnorm.normalize(&r.reward, &rs);
      if (norm_c) cnorm.normalize(&r.cost, &cs);
      buf.store(x.data(), u.data(), rs, cs, vr, vc, logp);
      ret += r.reward, cost += r.cost, ++len, ++steps;
      const bool done = r.terminated || r.truncated, epoch_end = t + 1 == per_epoch;
      if (done || epoch_end) {
        double lr = 0, lc = 0;
        if (!r.terminated) {  // time-out or epoch end: bootstrap from V(next obs)
          (norm_obs ? norm.apply(raw.data(), fin.data()) : (void)std::copy(raw.begin(), raw.end(), fin.begin()));
          algo_.values(fin.data(), lr, lc);
        }
        buf.finish_path(lr, lc);
        if (done) {
          sum_ret += ret, sum_cost += cost, sum_len += len;
          if (!window_.ret.empty()) window_.add(ret, cost, len);
          ++finished;
          ret = cost = 0;
          len = 0;
          if (!epoch_end) {
            env->reset(raw.data());
            observe(raw.data(), x.data());
          }
        }
      } else {
        observe(raw.data(), x.data());
      }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool windowed = !window_.ret.empty();
    const double mean_cost = windowed ? window_.mean(window_.cost) : finished ? sum_cost / finished : nan;
    buf.get(batch);
    m.clear();
    algo_.update(batch, mean_cost, m);
    algo_.end_epoch(ep, epochs);
    ++epoch_;
    const bool evaluated = (ep + 1) % std::max(1, s_.integer("eval_every")) == 0 || ep + 1 == epochs;
    if ((ep + 1) % std::max(1, s_.integer("eval_every")) == 0 || ep + 1 == epochs) {
      EpochRow row;
      row.steps = steps;
      row.epoch = ep + 1;
      row.episodes = finished;
      row.ep_ret = windowed ? window_.mean(window_.ret) : finished ? sum_ret / finished : nan;
      row.ep_cost = mean_cost;
      row.ep_len = windowed ? window_.mean(window_.len) : finished ? sum_len / finished : nan;
      row.value_r = sum_vr / per_epoch;
      row.value_c = sum_vc / per_epoch;
      row.speed = speed.mean();
      row.still_share = speed.still_share();
      row.time_total = elapsed_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      row.fps = steps / row.time_total;
      for (const auto& name : algo_.metric_names()) {
        double v = nan;
        for (int i = 0; i < m.n; ++i)
          if (name == m.names[i]) v = m.values[i];
        row.metrics.emplace_back(name, v);
      }
      on_epoch(row);
    }
    if (pause && epoch_ < epochs && pause(evaluated)) return false;
  }
  return true;
}

}  // namespace fdpi::rl
