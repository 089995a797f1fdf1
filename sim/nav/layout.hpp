// Layout sampling (spec §1.3): each object is drawn uniformly inside its placement
// region shrunk by its keepout, and rejected when closer than the sum of keepouts to
// any object already placed; 100 tries per object, 10,000 redraws of the whole layout.
#pragma once
#include <box2d/box2d.h>

#include <vector>

#include "sim/core/rng.hpp"

namespace fdpi::sim::nav {

struct Extents {
  double xmin, ymin, xmax, ymax;
};

struct Placement {
  double keepout = 0;       // keepout radius (m)
  bool fixed = false;       // a fixed location (a tiny box around it)
  b2Vec2 location{0, 0};    // used when fixed
  bool has_region = false;  // a placement region other than the task extents
  Extents region{0, 0, 0, 0};
};

struct Placed {
  b2Vec2 pos;
  double keepout;
};

constexpr int kTriesPerObject = 100;
constexpr int kLayoutRedraws = 10000;

// One uniform draw for placement p inside `extents` (or its own region).
b2Vec2 draw_point(Rng& rng, const Extents& extents, const Placement& p);
// True when q with keepout k clears every placed object (distance ≥ k + k_other).
bool clears(b2Vec2 q, double k, const std::vector<Placed>& placed);
// Draws positions for `order` into out (same order); false if every redraw failed.
bool sample_layout(Rng& rng, const Extents& extents, const std::vector<Placement>& order,
                   std::vector<b2Vec2>& out, std::vector<Placed>& scratch);
// Redraws one object against the others (goal resampling): up to `tries` draws.
bool resample_point(Rng& rng, const Extents& extents, const Placement& p, const std::vector<Placed>& others,
                    int tries, b2Vec2& out);

}  // namespace fdpi::sim::nav
