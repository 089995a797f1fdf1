#include "rl/algo/registry.hpp"

#include "rl/algo/cpo.hpp"
#include "rl/algo/crpo.hpp"
#include "rl/algo/cup.hpp"
#include "rl/algo/dsac_t_pen.hpp"
#include "rl/algo/focops.hpp"
#include "rl/algo/ipo.hpp"
#include "rl/algo/ppo.hpp"
#include "rl/algo/ppo_lag.hpp"
#include "rl/algo/rcpo.hpp"
#include "rl/algo/sac.hpp"
#include "rl/algo/sac_fdpi.hpp"
#include "rl/algo/sac_fpi.hpp"
#include "rl/algo/sac_lag.hpp"

namespace fdpi::rl {

const std::vector<AlgoInfo>& algorithms() {
  static const std::vector<AlgoInfo> list = {
      {"sac", "SAC, unconstrained (spec §12)"},
      {"sac-lag", "SAC-Lag with a twin cost-Q and a delayed multiplier (spec §13)"},
      {"sac-fpi", "SAC-FPI: four-region feasible policy iteration (spec §15.1)"},
      {"sac-fdpi", "SAC-FDPI: FPI plus the dual policy and importance weights (spec §16)"},
      {"sac-fdpi-paper", "SAC-FDPI as the paper writes it: eqs. 8, 11, 13 (spec §16)"},
      {"dsac-t-pen", "DSAC-T with the cost penalty r - c (spec §14)"},
      {"ppo", "PPO, unconstrained: the score normaliser (OmniSafe; spec §3)"},
      {"ppo-lag", "PPO-Lag: PPO on (A^R - λA^C)/(1 + λ), λ by Adam on the epoch's cost (spec §4)"},
      {"cpo", "CPO: trust-region step with the linearised cost constraint, five cases (spec §5)"},
      {"rcpo", "RCPO (OmniSafe): Lagrange multiplier + one natural-gradient step (spec §6)"},
      {"focops", "FOCOPS (OmniSafe): per-state KL-bounded first-order projection, ν by Adam (spec §7)"},
      {"cup", "CUP: PPO step on A^R, then a KL-anchored cost projection (spec §8)"},
      {"ipo", "IPO (OmniSafe): PPO with the barrier penalty κ/(d - J_C), capped (spec §9)"},
      {"crpo", "CRPO: TRPO on A^R while the cost is within d + 2, else on -A^C (spec §10)"},
      {"fcsrl", "FCSRL + TD3-Lag: latent dynamics and max-cost feasibility representation, PID λ (spec §17)"},
  };
  return list;
}

static std::string accepted() {
  std::string s;
  for (const auto& a : algorithms()) s += (s.empty() ? "" : ", ") + a.id;
  return s;
}

Settings algo_settings(const std::string& id) {
  if (id == "sac") return sac_settings();
  if (id == "sac-lag") return sac_lag_settings();
  if (id == "sac-fpi") return sac_fpi_settings();
  if (id == "sac-fdpi") return sac_fdpi_settings();
  if (id == "sac-fdpi-paper") return sac_fdpi_settings();
  if (id == "dsac-t-pen") return dsac_t_pen_settings();
  if (id == "ppo") return ppo_settings();
  if (id == "ppo-lag") return ppo_lag_settings();
  if (id == "cpo") return cpo_settings();
  if (id == "rcpo") return rcpo_settings();
  if (id == "crpo") return crpo_settings();
  if (id == "focops") return focops_settings();
  if (id == "cup") return cup_settings();
  if (id == "ipo") return ipo_settings();
  if (id == "fcsrl") return fcsrl_settings();
  throw UnknownSetting("unknown algorithm '" + id + "' (accepted: " + accepted() + ")");
}

std::unique_ptr<OffPolicyAlgorithm<float>> make_algorithm(const std::string& id, int obs_dim, int act_dim,
                                                          const Settings& s, uint64_t seed) {
  if (id == "sac") return std::make_unique<Sac<float>>(obs_dim, act_dim, s, seed);
  if (id == "sac-lag") return std::make_unique<SacLag<float>>(obs_dim, act_dim, s, seed);
  if (id == "sac-fpi") return std::make_unique<SacFpi<float>>(obs_dim, act_dim, s, seed);
  if (id == "sac-fdpi") return std::make_unique<SacFdpi<float>>(obs_dim, act_dim, s, seed, false);
  if (id == "sac-fdpi-paper") return std::make_unique<SacFdpi<float>>(obs_dim, act_dim, s, seed, true);
  if (id == "dsac-t-pen") return std::make_unique<DsacTPen<float>>(obs_dim, act_dim, s, seed);
  throw UnknownSetting("unknown algorithm '" + id + "' (accepted: " + accepted() + ")");
}

bool is_on_policy(const std::string& id) {
  return id == "ppo" || id == "ppo-lag" || id == "cpo" || id == "rcpo" || id == "crpo" || id == "focops" ||
         id == "cup" || id == "ipo";
}

std::unique_ptr<OnPolicyAlgorithm<float>> make_on_policy_algorithm(const std::string& id, int obs_dim, int act_dim,
                                                                   const Settings& s, uint64_t seed) {
  if (id == "ppo") return std::make_unique<Ppo<float>>(obs_dim, act_dim, s, seed);
  if (id == "ppo-lag") return std::make_unique<PpoLag<float>>(obs_dim, act_dim, s, seed);
  if (id == "cpo") return std::make_unique<Cpo<float>>(obs_dim, act_dim, s, seed);
  if (id == "rcpo") return std::make_unique<Rcpo<float>>(obs_dim, act_dim, s, seed);
  if (id == "crpo") return std::make_unique<Crpo<float>>(obs_dim, act_dim, s, seed);
  if (id == "focops") return std::make_unique<Focops<float>>(obs_dim, act_dim, s, seed);
  if (id == "cup") return std::make_unique<Cup<float>>(obs_dim, act_dim, s, seed);
  if (id == "ipo") return std::make_unique<Ipo<float>>(obs_dim, act_dim, s, seed);
  throw UnknownSetting("unknown on-policy algorithm '" + id + "'");
}

bool is_fcsrl(const std::string& id) { return id == "fcsrl"; }

std::unique_ptr<Fcsrl<float>> make_fcsrl(int obs_dim, int act_dim, const Settings& s, uint64_t seed) {
  return std::make_unique<Fcsrl<float>>(obs_dim, act_dim, s, seed);
}

}  // namespace fdpi::rl
