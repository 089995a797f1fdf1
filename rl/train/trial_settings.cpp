#include "rl/train/trial_settings.hpp"

#include <cstdio>

#include "rl/algo/registry.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"
#include "sim/core/memory.hpp"

namespace fdpi::rl {

Settings trial_settings(const std::string& algo) {
  Settings s = algo_settings(algo);
  if (is_fcsrl(algo))
    declare_fcsrl_trainer_settings(s);
  else if (!is_on_policy(algo))
    declare_trainer_settings(s);
  s.def("checkpoint_every", 600, "seconds between periodic checkpoints (0: only at evaluations and signals)", real(0, 1e9))
      .def("checkpoint_at_eval", 1, "1: write a checkpoint after every progress row", flag());
  if (algo == "sac-fdpi-paper") s.set("is_beta=1", algo);  // eq. (8): an undecayed product
  return s;
}

namespace {
std::string gib(double b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f GiB", b / (1024.0 * 1024 * 1024));
  return buf;
}
// parameters of an MLP in → hidden^layers → out
double mlp_params(double in, double h, double layers, double out) {
  return in * h + h + (layers - 1) * (h * h + h) + h * out + out;
}
}  // namespace

double trial_memory_bytes(const std::string& algo, int obs_dim, int act_dim, const Settings& s, std::string& detail) {
  const double od = obs_dim, ad = act_dim, f = sizeof(float);
  const double h = s["hidden"];
  double replay = 0, nets = 0, acts = 0, rollout = 0;
  const double envs = sim::env_memory_bytes(s.has("num_envs") ? s["num_envs"] : 1);
  if (is_on_policy(algo)) {
    rollout = s["steps_per_epoch"] * (od + ad + 12) * f * 3;  // buffer, batch, minibatch copies
    nets = 3 * mlp_params(od, h, 2, ad) * 6 * f;
    acts = s["steps_per_epoch"] * h * 2 * 8 * f;
  } else if (is_fcsrl(algo)) {
    replay = s["buffer"] * ((2 * od + ad + 2) * f + 3);
    const double z = s["z_dim"];
    nets = 30 * mlp_params(od + ad + 2 * z, h, 2, std::max(z, s["buckets"])) * 5 * f;
    acts = 16 * s["batch"] * s["nstep"] * h * 2 * 10 * f;
  } else {
    replay = s["buffer"] * ((2 * od + ad + 5) * f + 2);
    const double L = s["layers"];
    const double critics = 8, policies = 2;  // the most any member of the family holds (SAC-FDPI)
    nets = (critics * 5 * mlp_params(od + ad, h, L, 2) + policies * 4 * mlp_params(od, h, L, 2 * ad)) * f;
    acts = (critics + policies) * s["batch"] * h * L * 8 * f;
  }
  const double total = replay + nets + acts + rollout + envs;
  detail = "replay " + gib(replay) + ", networks " + gib(nets) + ", activations " + gib(acts) + ", rollout " +
           gib(rollout) + ", envs " + gib(envs);
  return total;
}

}  // namespace fdpi::rl
