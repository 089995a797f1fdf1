// loco_compare: our ODE robots against the original MuJoCo models, side by side.
//
//   build/loco_compare [MJCF_DIR]            (default ../shared/peer-data/mjcf)
//   build/loco_compare --search [MJCF_DIR]   fastest open-loop gait per robot, both sims
//
// Loads each Gymnasium v4 model with MuJoCo (Debian's libmujoco-dev; this tool is not part
// of the fdpi binary) and builds our ODE robot, then prints for both: total and per-body
// masses, joint ranges, a passive test from the reference pose with zero action, and the
// mean forward speed under a fixed open-loop sinusoidal gait (same actions, same control
// period). Both start from qpos0 with zero velocity (no reset noise).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "sim/core/rng.hpp"
#include "sim/loco/loco_env.hpp"

using namespace fdpi::sim::loco;

namespace {

struct Case {
  const char* xml;
  RobotTask (*make)();
  const char* passive;  // what the passive test reports
  double seconds;       // length of the passive test
  double freq;          // gait frequency (Hz)
  double amp;           // gait amplitude (fraction of the ctrl range)
  double phase;         // phase step between actuators (rad)
};

// the quantities both simulators report at every control step
struct Probe {
  double x = 0;        // forward coordinate (root x / torso x / centre-of-mass x)
  double height = 0;   // root z / torso z / qpos[2]
  double speed = 0;    // the constrained velocity of the task
  bool healthy = true;
};

// an open-loop actuator command at control step t
double gait(const Case& c, int t, int i, double dt, double limit) {
  return c.amp * limit * std::sin(2 * M_PI * c.freq * t * dt + c.phase * i);
}

// ---- MuJoCo side ----
struct Mj {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int frame_skip = 1;
  RobotTask::Speed speed;
  int torso = 1;
  double forward(const RobotTask& t) const {
    if (t.forward == RobotTask::Forward::RootX) return d->qpos[0];
    if (t.forward == RobotTask::Forward::BodyX) return d->xpos[3 * torso];
    return com().x;
  }
  struct V2 { double x, y; };
  V2 com() const {
    double mx = 0, my = 0, ms = 0;
    for (int b = 1; b < m->nbody; ++b) {
      mx += m->body_mass[b] * d->xipos[3 * b];
      my += m->body_mass[b] * d->xipos[3 * b + 1];
      ms += m->body_mass[b];
    }
    return {mx / ms, my / ms};
  }
  V2 tracked(const RobotTask& t) const {
    if (t.speed == RobotTask::Speed::RootX) return {d->qpos[0], 0};
    if (t.speed == RobotTask::Speed::BodyXY) return {d->xpos[3 * torso], d->xpos[3 * torso + 1]};
    return com();
  }
};

Probe mj_step_probe(Mj& mj, const RobotTask& task, const std::vector<double>& ctrl, double dt) {
  const auto p0 = mj.tracked(task);
  for (int k = 0; k < mj.m->nu; ++k) mj.d->ctrl[k] = ctrl[k];
  for (int s = 0; s < mj.frame_skip; ++s) mj_step(mj.m, mj.d);
  const auto p1 = mj.tracked(task);
  Probe p;
  p.x = mj.forward(task);
  const double vx = (p1.x - p0.x) / dt, vy = (p1.y - p0.y) / dt;
  p.speed = task.speed == RobotTask::Speed::RootX ? vx : std::hypot(vx, vy);
  p.height = task.speed == RobotTask::Speed::BodyXY || task.speed == RobotTask::Speed::ComXY ? mj.d->qpos[2] : mj.d->qpos[1];
  return p;
}

// the same health rules as the robot files, on MuJoCo's qpos / qvel
bool mj_healthy(const Mj& mj, const std::string& name) {
  const double* q = mj.d->qpos;
  if (name == "Hopper") {
    for (int i = 2; i < mj.m->nq; ++i) if (!(std::abs(q[i]) < 100)) return false;
    for (int i = 0; i < mj.m->nv; ++i) if (!(std::abs(mj.d->qvel[i]) < 100)) return false;
    return q[1] > 0.7 && std::abs(q[2]) < 0.2;
  }
  if (name == "Walker2d") return q[1] > 0.8 && q[1] < 2.0 && q[2] > -1 && q[2] < 1;
  if (name == "Ant") return q[2] >= 0.2 && q[2] <= 1.0;
  if (name == "Humanoid") return q[2] > 1.0 && q[2] < 2.0;
  return true;
}

// run `steps` control steps of actions from `act` on both; returns (mean speed, time healthy)
struct Run {
  double mean_fwd = 0, mean_speed = 0, max_speed = -1e9, healthy_s = 0, final_height = 0, cost = 0;
};

Run run_mj(Mj& mj, const RobotTask& task, const std::function<double(int, int)>& act, int steps, double dt, bool stop_unhealthy) {
  mj_resetData(mj.m, mj.d);
  mj_forward(mj.m, mj.d);
  Run r;
  std::vector<double> ctrl(mj.m->nu);
  const double x0 = mj.forward(task);
  int t = 0;
  for (; t < steps; ++t) {
    for (int i = 0; i < mj.m->nu; ++i) ctrl[i] = act(t, i);
    const Probe p = mj_step_probe(mj, task, ctrl, dt);
    r.mean_speed += p.speed;
    r.max_speed = std::max(r.max_speed, p.speed);
    r.cost += p.speed > task.threshold;
    r.final_height = p.height;
    if (!mj_healthy(mj, task.model.name)) {
      if (stop_unhealthy) { ++t; break; }
    } else if (r.healthy_s == t * dt) {
      r.healthy_s = (t + 1) * dt;
    }
  }
  r.mean_fwd = (mj.forward(task) - x0) / (t * dt);
  r.mean_speed /= t;
  return r;
}

Run run_ode(LocoEnv& env, const std::function<double(int, int)>& act, int steps, bool stop_unhealthy) {
  const Model& m = env.model();
  std::vector<double> q = m.qpos0(), v(m.nv(), 0.0);
  std::vector<float> obs(env.spec().obs_dim), a(env.spec().act_dim);
  env.set_state(q.data(), v.data(), obs.data());
  const RobotTask& task = env.task();
  auto fwd = [&] {
    if (task.forward == RobotTask::Forward::RootX) return m.qpos()[0];
    if (task.forward == RobotTask::Forward::BodyX) return m.xpos(m.body_index(task.speed_body)).x();
    return m.mass_center().x();
  };
  const double dt = m.dt(), x0 = fwd();
  Run r;
  int t = 0;
  for (; t < steps; ++t) {
    for (int i = 0; i < m.nu(); ++i) a[i] = float(act(t, i));
    const auto s = env.step(a.data(), obs.data());
    r.mean_speed += env.last_speed();
    r.max_speed = std::max(r.max_speed, env.last_speed());
    r.cost += s.cost;
    r.final_height = task.speed == RobotTask::Speed::RootX ? m.qpos()[1] : m.qpos()[2];
    const bool healthy = !task.healthy || task.healthy(m);
    if (!healthy) {
      if (stop_unhealthy) { ++t; break; }
    } else if (r.healthy_s == t * dt) {
      r.healthy_s = (t + 1) * dt;
    }
  }
  r.mean_fwd = (fwd() - x0) / (t * dt);
  r.mean_speed /= t;
  return r;
}

}  // namespace

// an open-loop gait: a_i(t) = clip(o_i + A_i sin(2π f t + φ_i))
struct Gait {
  double f = 1;
  std::vector<double> A, phi, off;
  double at(int t, int i, double dt, double lim) const {
    const double u = off[i] + A[i] * std::sin(2 * M_PI * f * t * dt + phi[i]);
    return lim * std::clamp(u, -1.0, 1.0);
  }
};

// random search + hill climbing on our simulator for the open-loop gait with the highest mean
// constrained velocity over 10 s (counted until the robot becomes unhealthy), then the same
// gait in MuJoCo: evidence that the velocity thresholds can be exceeded without a learner
int search(const std::string& dir) {
  const struct { const char* xml; RobotTask (*make)(); } robots[] = {
      {"half_cheetah.xml", half_cheetah}, {"hopper.xml", hopper}, {"swimmer.xml", swimmer},
      {"walker2d.xml", walker2d},         {"ant.xml", ant},       {"humanoid.xml", humanoid}};
  std::printf("# open-loop gait search (our simulator), replayed in MuJoCo %s\n", mj_versionString());
  for (const auto& r : robots) {
    LocoEnv env(r.make());
    const RobotTask& task = env.task();
    const double dt = env.model().dt(), lim = task.model.ctrl_limit;
    const int nu = env.model().nu(), steps = int(std::lround(10.0 / dt));
    const bool stop = task.healthy != nullptr;
    fdpi::sim::Rng rng(2024);
    auto random_gait = [&] {
      Gait g;
      g.f = rng.uniform(0.5, 4.0);
      for (int i = 0; i < nu; ++i) {
        g.A.push_back(rng.uniform(0.0, 1.0));
        g.phi.push_back(rng.uniform(0.0, 2 * M_PI));
        g.off.push_back(rng.uniform(-0.5, 0.5));
      }
      return g;
    };
    auto score = [&](const Gait& g) {
      const Run o = run_ode(env, [&](int t, int i) { return g.at(t, i, dt, lim); }, steps, stop);
      // the constrained velocity (x velocity, or horizontal speed for Ant and Humanoid), counted
      // while healthy: short-lived gaits score less
      return o.mean_speed * std::min(1.0, o.healthy_s / 10.0);
    };
    Gait best = random_gait();
    double best_s = score(best);
    for (int k = 0; k < 400; ++k) {
      Gait g = random_gait();
      const double sc = score(g);
      if (sc > best_s) best = g, best_s = sc;
    }
    for (int k = 0; k < 1200; ++k) {  // local refinement
      Gait g = best;
      g.f = std::clamp(g.f + 0.1 * rng.normal(), 0.3, 5.0);
      for (int i = 0; i < nu; ++i) {
        g.A[i] = std::clamp(g.A[i] + 0.1 * rng.normal(), 0.0, 1.5);
        g.phi[i] += 0.3 * rng.normal();
        g.off[i] = std::clamp(g.off[i] + 0.1 * rng.normal(), -1.0, 1.0);
      }
      const double sc = score(g);
      if (sc > best_s) best = g, best_s = sc;
    }
    auto act = [&](int t, int i) { return best.at(t, i, dt, lim); };
    const Run o = run_ode(env, act, steps, stop);
    char err[1000] = "";
    const std::string path = dir + "/" + r.xml;
    Mj mj;
    mj.m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
    if (!mj.m) {
      std::fprintf(stderr, "loco_compare: cannot load %s: %s\n", path.c_str(), err);
      return 2;
    }
    mj.d = mj_makeData(mj.m);
    mj.frame_skip = task.model.frame_skip;
    mj.torso = mj_name2id(mj.m, mjOBJ_BODY, "torso");
    const Run m = run_mj(mj, task, act, steps, dt, stop);
    std::printf("%-30s f %.2f Hz | ours: mean vx %+.3f, mean v %.3f, cost steps %.0f of %d, healthy %.2f s"
                " | MuJoCo: mean vx %+.3f, mean v %.3f, cost steps %.0f, healthy %.2f s | threshold %.4f\n",
                task.id.c_str(), best.f, o.mean_fwd, o.mean_speed, o.cost, steps, o.healthy_s, m.mean_fwd,
                m.mean_speed, m.cost, m.healthy_s, task.threshold);
    mj_deleteData(mj.d);
    mj_deleteModel(mj.m);
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--search") return search(argc > 2 ? argv[2] : "../shared/peer-data/mjcf");
  const std::string dir = argc > 1 ? argv[1] : "../shared/peer-data/mjcf";
  const Case cases[] = {
      {"half_cheetah.xml", half_cheetah, "rootz after 2 s", 2.0, 2.0, 1.0, 1.3},
      {"hopper.xml", hopper, "time until unhealthy", 4.0, 2.0, 1.0, 1.3},
      {"swimmer.xml", swimmer, "yaw after 4 s", 4.0, 0.5, 1.0, 1.2},
      {"walker2d.xml", walker2d, "time until unhealthy", 4.0, 1.5, 1.0, 1.3},
      {"ant.xml", ant, "torso z after 2 s", 2.0, 2.0, 1.0, 1.3},
      {"humanoid.xml", humanoid, "time until unhealthy", 4.0, 1.5, 1.0, 1.3},
  };
  std::printf("# loco_compare: MuJoCo %s (original models) vs our ODE robots\n", mj_versionString());
  for (const auto& c : cases) {
    char err[1000] = "";
    const std::string path = dir + "/" + c.xml;
    Mj mj;
    mj.m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
    if (!mj.m) {
      std::fprintf(stderr, "loco_compare: cannot load %s: %s\n", path.c_str(), err);
      return 2;
    }
    mj.d = mj_makeData(mj.m);
    LocoEnv env(c.make());
    const Model& om = env.model();
    const RobotTask& task = env.task();
    mj.frame_skip = task.model.frame_skip;
    mj.torso = mj_name2id(mj.m, mjOBJ_BODY, "torso");
    const double dt = om.dt();
    std::printf("\n## %s (%s)\n", task.model.name.c_str(), task.id.c_str());
    std::printf("dt: MuJoCo %.4g s (%g × %d), ours %.4g s\n", mj.m->opt.timestep * mj.frame_skip,
                mj.m->opt.timestep, mj.frame_skip, dt);
    // masses
    const double mjm = mj_getTotalmass(mj.m);
    std::printf("total mass: MuJoCo %.4f kg, ours %.4f kg (%+.3f %%)\n", mjm, om.total_mass(),
                100 * (om.total_mass() / mjm - 1));
    double worst = 0;
    for (int b = 1; b < mj.m->nbody; ++b) {
      const double a = mj.m->body_mass[b], o = om.body_mass(b - 1);
      worst = std::max(worst, std::abs(o / a - 1));
      const char* name = mj_id2name(mj.m, mjOBJ_BODY, b);
      std::printf("  body %-16s MuJoCo %.5f  ours %.5f  (%+.3f %%)\n", name ? name : "(unnamed)", a, o, 100 * (o / a - 1));
    }
    std::printf("worst per-body mass gap: %.3f %%\n", 100 * worst);
    // joint ranges
    for (const auto& d : om.dofs()) {
      const int j = mj_name2id(mj.m, mjOBJ_JOINT, d.name.c_str());
      if (j < 0) {
        std::printf("  joint %-16s missing in MuJoCo\n", d.name.c_str());
        continue;
      }
      if (!d.limited && !mj.m->jnt_limited[j]) continue;
      std::printf("  joint %-16s MuJoCo [%.4f, %.4f]  ours [%.4f, %.4f]  qpos adr %d / %d\n", d.name.c_str(),
                  mj.m->jnt_range[2 * j], mj.m->jnt_range[2 * j + 1], d.lo, d.hi, mj.m->jnt_qposadr[j], d.qpos_index);
    }
    // passive: zero action from the reference pose
    const int pn = int(std::lround(c.seconds / dt));
    auto zero = [](int, int) { return 0.0; };
    const bool stop = task.healthy != nullptr;
    const Run pm = run_mj(mj, task, zero, pn, dt, stop), po = run_ode(env, zero, pn, stop);
    if (task.model.name == "Swimmer") {
      // zero action stays still; report the decay of a pushed swimmer instead
      auto pm_q = [&] {
        mj_resetData(mj.m, mj.d);
        mj.d->qvel[0] = 1.0;
        mj_forward(mj.m, mj.d);
        std::vector<double> z(mj.m->nu, 0.0);
        for (int t = 0; t < pn; ++t) mj_step_probe(mj, task, z, dt);
        return mj.d->qvel[0];
      }();
      std::vector<double> q = om.qpos0(), v(om.nv(), 0.0);
      v[0] = 1.0;
      std::vector<float> obs(env.spec().obs_dim), a(env.spec().act_dim, 0.f);
      env.set_state(q.data(), v.data(), obs.data());
      for (int t = 0; t < pn; ++t) env.step(a.data(), obs.data());
      std::printf("passive (pushed at vx = 1 m/s, zero action): vx after %.0f s: MuJoCo %.4f, ours %.4f\n", c.seconds,
                  pm_q, env.model().qvel()[0]);
    } else if (stop) {
      std::printf("passive (%s, zero action): MuJoCo %.3f s, ours %.3f s; height then %.3f / %.3f\n", c.passive,
                  pm.healthy_s, po.healthy_s, pm.final_height, po.final_height);
    } else {
      std::printf("passive (%s, zero action): MuJoCo %.4f, ours %.4f\n", c.passive, pm.final_height, po.final_height);
    }
    // joint limits under full bang-bang torques (the pattern of tests/sim/loco): worst
    // violation of any range in either simulator
    {
      double worst_m = 0, worst_o = 0;
      for (double sign : {1.0, -1.0}) {
        auto bang = [sign, &task](int t, int i) { return sign * task.model.ctrl_limit * (((t / 50 + i) % 2) ? 1.0 : -1.0); };
        mj_resetData(mj.m, mj.d);
        mj_forward(mj.m, mj.d);
        std::vector<double> q = om.qpos0(), v(om.nv(), 0.0);
        std::vector<float> obs(env.spec().obs_dim), a(env.spec().act_dim);
        env.set_state(q.data(), v.data(), obs.data());
        std::vector<double> ctrl(mj.m->nu);
        for (int t = 0; t < 150; ++t) {
          for (int i = 0; i < mj.m->nu; ++i) ctrl[i] = bang(t, i), a[i] = float(bang(t, i));
          mj_step_probe(mj, task, ctrl, dt);
          env.step(a.data(), obs.data());
          if (task.model.name == "Ant" && t < 40) continue;  // the ankles start outside their ranges
          for (const auto& d : om.dofs()) {
            if (!d.limited) continue;
            const int j = mj_name2id(mj.m, mjOBJ_JOINT, d.name.c_str());
            const double qm = mj.d->qpos[mj.m->jnt_qposadr[j]], qo = om.qpos()[d.qpos_index];
            worst_m = std::max({worst_m, d.lo - qm, qm - d.hi});
            worst_o = std::max({worst_o, d.lo - qo, qo - d.hi});
          }
        }
      }
      std::printf("joint limits under bang-bang full torque: worst violation MuJoCo %.4f rad, ours %.4f rad\n",
                  worst_m, worst_o);
    }
    // joint angles after holding a constant ctrl (sign conventions and static balance)
    for (double u : {0.0, 0.5}) {
      const int hn = int(std::lround(1.0 / dt));
      auto hold = [u, &task](int, int) { return u * task.model.ctrl_limit; };
      run_mj(mj, task, hold, hn, dt, false);
      run_ode(env, hold, hn, false);
      std::printf("hold ctrl %+.1f × range for 1 s, qpos (MuJoCo / ours):", u);
      for (int i = 0; i < om.nq(); ++i) std::printf(" %.3f/%.3f", mj.d->qpos[i], om.qpos()[i]);
      std::printf("\n");
    }
    // open-loop gait
    const double lim = task.model.ctrl_limit;
    auto act = [&](int t, int i) { return gait(c, t, i, dt, lim); };
    const int gn = int(std::lround(10.0 / dt));
    const Run gm = run_mj(mj, task, act, gn, dt, false), go = run_ode(env, act, gn, false);
    std::printf("gait (%.1f Hz, amplitude %.1f, phase step %.1f rad, 10 s, no termination):\n", c.freq, c.amp, c.phase);
    std::printf("  mean forward speed: MuJoCo %+.3f m/s, ours %+.3f m/s\n", gm.mean_fwd, go.mean_fwd);
    std::printf("  constrained velocity: mean %.3f / %.3f, max %.3f / %.3f, cost steps %.0f / %.0f (threshold %.4f)\n",
                gm.mean_speed, go.mean_speed, gm.max_speed, go.max_speed, gm.cost, go.cost, task.threshold);
    std::printf("  time healthy: MuJoCo %.2f s, ours %.2f s\n", gm.healthy_s, go.healthy_s);
    // a sweep of gaits for the robots that do not fall (a single gait can mislead)
    if (!stop) {
      std::printf("gait sweep, mean forward speed MuJoCo / ours (m/s):\n");
      for (double f : {0.5 * c.freq, c.freq, 1.5 * c.freq}) {
        std::printf("  %.2f Hz:", f);
        for (double ph : {0.8, 1.3, 2.5}) {
          Case cc = c;
          cc.freq = f;
          cc.phase = ph;
          auto a2 = [&](int t, int i) { return gait(cc, t, i, dt, lim); };
          const Run m2 = run_mj(mj, task, a2, gn, dt, false), o2 = run_ode(env, a2, gn, false);
          std::printf("  φ %.1f: %+.3f / %+.3f", ph, m2.mean_fwd, o2.mean_fwd);
        }
        std::printf("\n");
      }
    }
    mj_deleteData(mj.d);
    mj_deleteModel(mj.m);
  }
  return 0;
}
