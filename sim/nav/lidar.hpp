// Pseudo-lidar (spec §1.6): 16 bins over the full circle per object group, linear
// closeness, aliasing into the neighbouring bins. Analytic, no ray casting.
#pragma once
#include <box2d/box2d.h>

namespace fdpi::sim::nav {

constexpr int kLidarBins = 16;

// Adds the points pts[0..n) to the 16 bins in out (which the caller zeroes), as seen
// from a body at `pos` whose +x axis points along `yaw`.
void pseudo_lidar(const b2Vec2* pts, int n, b2Vec2 pos, double yaw, double max_dist, float* out);

}  // namespace fdpi::sim::nav
