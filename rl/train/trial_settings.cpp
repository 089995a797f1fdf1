#include "rl/train/trial_settings.hpp"

#include "rl/algo/registry.hpp"
#include "rl/train/fcsrl_trainer.hpp"
#include "rl/train/off_policy.hpp"

namespace fdpi::rl {

Settings trial_settings(const std::string& algo) {
  Settings s = algo_settings(algo);
  if (is_fcsrl(algo))
    declare_fcsrl_trainer_settings(s);
  else if (!is_on_policy(algo))
    declare_trainer_settings(s);
  s.def("checkpoint_every", 600, "seconds between periodic checkpoints (0: only at evaluations and signals)")
      .def("checkpoint_at_eval", 1, "1: write a checkpoint after every progress row");
  if (algo == "sac-fdpi-paper") s.set("is_beta=1", algo);  // eq. (8): an undecayed product
  return s;
}

}  // namespace fdpi::rl
