// OmniSafe's naive Lagrange multiplier (spec algorithms §2.6): λ optimised by Adam on the
// loss −λ(Ĵ_C − d), i.e. gradient ascent on λ(Ĵ_C − d), then projected to [0, upper].
// Ĵ_C is the mean episode cost of the current epoch's finished episodes (the OS-Y fork);
// Adam normalises the scalar gradient, so λ moves by about ±lr per update.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>

#include "rl/nn/adam.hpp"

namespace fdpi::rl {

class Lagrange {
 public:
  Lagrange(double init, double lr, double cost_limit, double upper = std::numeric_limits<double>::infinity())
      : lambda_(std::max(init, 0.0)), limit_(cost_limit), upper_(upper), adam_(1, nn::AdamConfig{lr, 0.9, 0.999, 1e-8, 0.0}) {}

  // one update from the epoch's mean episode cost
  void update(double mean_ep_cost) {
    double p = lambda_;
    const double g = -(mean_ep_cost - limit_);  // d/dλ of −λ(Ĵ_C − d)
    adam_.step(&p, &g);
    lambda_ = std::clamp(p, 0.0, upper_);
  }
  double value() const { return lambda_; }
  void persist(sim::StateIO& io) {
    io.val("lagrange.lambda", lambda_);
    adam_.persist(io);
  }

 private:
  double lambda_, limit_, upper_;
  nn::Adam<double> adam_;
};

}  // namespace fdpi::rl
