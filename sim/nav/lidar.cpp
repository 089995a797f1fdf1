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

void ray_lidar(const b2Vec2* pts, int n, double r, b2Vec2 pos, double yaw, int bins, float* out) {
  constexpr double pi = std::numbers::pi;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (int k = 0; k < bins; ++k) out[k] = 0.f;
  for (int i = 0; i < n; ++i) {
    const double dx = double(pts[i].x) - pos.x, dy = double(pts[i].y) - pos.y;
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    const double d = std::hypot(x, y), theta = std::atan2(y, x);
    const bool inside = d < r;
    for (int k = 0; k < bins; ++k) {
      const double ray = -pi + 2 * pi * k / bins;
      // the disc centre's offset from the ray: along it and across it
      const double a = theta - ray;
      const double along = d * std::cos(a), across = std::min(d * std::abs(std::sin(a)), r);
      const double half_chord = std::sqrt(std::max(0.0, r * r - across * across));
      double v;
      if (inside) {
        v = std::exp(along + half_chord);  // t_leave
      } else {
        const double t_enter = along - half_chord;
        const bool meets = d * std::abs(std::sin(a)) <= r;
        v = meets && t_enter > 0 ? std::exp(-t_enter) : 0.0;
      }
      out[k] = std::max(out[k], float(v));
    }
  }
}

void compass(b2Vec2 target, b2Vec2 pos, double yaw, float* out) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double dx = double(target.x) - pos.x, dy = double(target.y) - pos.y;
  const double x = c * dx + s * dy, y = -s * dx + c * dy;
  const double d = std::hypot(x, y);
  out[0] = float(x / (d + 0.001));
  out[1] = float(y / (d + 0.001));
  out[2] = float(std::exp(-d));
}

}  // namespace fdpi::sim::nav
