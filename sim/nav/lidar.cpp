#include "sim/nav/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fdpi::sim::nav {

void pseudo_lidar(const b2Vec2* pts, int n, b2Vec2 pos, double yaw, double max_dist, float* out) {
  constexpr double two_pi = 2 * std::numbers::pi;
  constexpr double bin_size = two_pi / kLidarBins;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int i = 0; i < n; ++i) {
    // egocentric vector in the body frame (xy)
    const double dx = double(pts[i].x) - pos.x, dy = double(pts[i].y) - pos.y;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    const double d = std::hypot(x, y);
    // angle counter-clockwise from body +x, in [0, 2π)
    double theta = std::atan2(y, x);
    if (theta < 0) theta += two_pi;
    int b = int(theta / bin_size);
    if (b >= kLidarBins) b = kLidarBins - 1;
    // linear closeness: 1 at the agent, 0 at or beyond max_dist
    const float sense = float(std::max(0.0, max_dist - d) / max_dist);
    out[b] = std::max(out[b], sense);
    // aliasing into the neighbours, weighted by the position inside the bin
    const float a = float((theta - b * bin_size) / bin_size);
    const int up = (b + 1) % kLidarBins, down = (b + kLidarBins - 1) % kLidarBins;
    out[up] = std::max(out[up], a * sense);
    out[down] = std::max(out[down], (1 - a) * sense);
  }
}

}  // namespace fdpi::sim::nav
