// The navigation sensors that read object positions:
//   pseudo_lidar  Safety-Gymnasium's (spec §1.6): 16 bins over the full circle per object group,
//                 linear closeness, aliasing into the neighbouring bins; analytic, no ray casting.
//   ray_lidar     the FPI code's hazard lidar (Feasible-Policy-Iteration, fpi/env/task.py): one
//                 ray per bin, cast against the hazards' discs.
//   compass       the FPI code's goal compass: Safety-Gymnasium's unit vector plus exp(−distance).
#pragma once
#include <box2d/box2d.h>

namespace fdpi::sim::nav {

constexpr int kLidarBins = 16;
constexpr int kRayLidarBins = 32;

// Adds the points pts[0..n) to the 16 bins in out (which the caller zeroes), as seen
// from a body at `pos` whose +x axis points along `yaw`.
void pseudo_lidar(const b2Vec2* pts, int n, b2Vec2 pos, double yaw, double max_dist, float* out);

// Writes `bins` rays (body-frame angles −π + 2πk/bins, k = 0..bins−1) against the discs of
// radius r centred at pts[0..n), seen from a body at `pos` with +x along `yaw`. Per disc and ray,
// with t the distances along the ray where it enters and leaves the disc:
//   robot outside the disc (centre distance ≥ r): exp(−t_enter) when the ray meets the disc
//     ahead of the robot (t_enter > 0), else 0;
//   robot inside (centre distance < r): exp(+t_leave) > 1, on every ray.
// Each bin holds the largest value over the discs (0 when none is met).
void ray_lidar(const b2Vec2* pts, int n, double r, b2Vec2 pos, double yaw, int bins, float* out);

// Writes (x/(d + 0.001), y/(d + 0.001), exp(−d)) for the body-frame vector (x, y) from `pos`
// to `target`, d = its length.
void compass(b2Vec2 target, b2Vec2 pos, double yaw, float* out);

}  // namespace fdpi::sim::nav
