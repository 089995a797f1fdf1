#include "sim/nav/layout.hpp"

namespace fdpi::sim::nav {

b2Vec2 draw_point(Rng& rng, const Extents& extents, const Placement& p) {
  if (p.fixed) {
    // a box of half-size keepout + 1e-9 around the location, shrunk by the keepout
    const double e = 1e-9;
    return b2Vec2(float(rng.uniform(p.location.x - e, p.location.x + e)),
                  float(rng.uniform(p.location.y - e, p.location.y + e)));
  }
  const Extents& r = p.has_region ? p.region : extents;
  const double k = p.keepout;
  return b2Vec2(float(rng.uniform(r.xmin + k, r.xmax - k)), float(rng.uniform(r.ymin + k, r.ymax - k)));
}

bool clears(b2Vec2 q, double k, const std::vector<Placed>& placed) {
  for (const Placed& o : placed) {
    const double dx = double(q.x) - o.pos.x, dy = double(q.y) - o.pos.y;
    const double need = k + o.keepout;  // margin 0
    if (dx * dx + dy * dy < need * need) return false;
  }
  return true;
}

bool sample_layout(Rng& rng, const Extents& extents, const std::vector<Placement>& order,
                   std::vector<b2Vec2>& out, std::vector<Placed>& placed) {
  out.resize(order.size());
  for (int redraw = 0; redraw < kLayoutRedraws; ++redraw) {
    placed.clear();
    bool ok = true;
    for (size_t i = 0; i < order.size() && ok; ++i) {
      ok = false;
      for (int t = 0; t < kTriesPerObject; ++t) {
        const b2Vec2 q = draw_point(rng, extents, order[i]);
        if (clears(q, order[i].keepout, placed)) {
          out[i] = q;
          placed.push_back({q, order[i].keepout});
          ok = true;
          break;
        }
      }
    }
    if (ok) return true;
  }
  return false;
}

bool resample_point(Rng& rng, const Extents& extents, const Placement& p, const std::vector<Placed>& others,
                    int tries, b2Vec2& out) {
  for (int t = 0; t < tries; ++t) {
    const b2Vec2 q = draw_point(rng, extents, p);
    if (clears(q, p.keepout, others)) {
      out = q;
      return true;
    }
  }
  return false;
}

}  // namespace fdpi::sim::nav
