#include "sim/render/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace fdpi::sim::render {
namespace {

struct Rgb {
  unsigned char r, g, b;
};
constexpr Rgb kBackground{250, 250, 250}, kHazard{70, 110, 220}, kGoal{60, 190, 90}, kVase{40, 180, 190},
    kPillar{120, 80, 170}, kButton{240, 150, 30}, kGremlin{200, 40, 160}, kBox{230, 200, 40},
    kAgentSafe{40, 40, 40}, kAgentCost{220, 30, 30}, kWall{150, 150, 150}, kCircle{200, 230, 200},
    kExtra{30, 140, 230};

std::string hex(Rgb c) {
  char s[8];
  std::snprintf(s, sizeof s, "#%02x%02x%02x", c.r, c.g, c.b);
  return s;
}

// world → pixel mapping (y up in the world, down in the image)
struct View {
  double x0, y1, scale;
  double px(double x) const { return (x - x0) * scale; }
  double py(double y) const { return (y1 - y) * scale; }
};
View make_view(const Trace& t, int pixels) {
  const double w = t.extents.xmax - t.extents.xmin, h = t.extents.ymax - t.extents.ymin;
  return {t.extents.xmin, t.extents.ymax, pixels / std::max(w, h)};
}

}  // namespace

Trace begin_trace(const nav::NavEnv& env) {
  const nav::Scene& s = env.scene();
  const nav::NavTaskConfig& c = env.task().config();
  Trace t;
  t.title = env.spec().id;
  const double m = 0.5;
  t.extents = {c.extents.xmin - m, c.extents.ymin - m, c.extents.xmax + m, c.extents.ymax + m};
  if (c.task == "Circle") t.extents = {-2.2, -2.2, 2.2, 2.2};
  t.hazard_size = c.hazard_size;
  t.hazards = s.hazards;
  t.pillars = s.pillars;
  t.buttons = s.buttons;
  t.gremlin_anchors = s.gremlin_anchor;
  t.goal_button = s.goal_button;
  if (c.task != "Circle") t.goals.push_back(s.goal);
  for (b2Body* v : s.vases) t.vases_start.push_back(v->GetPosition());
  if (s.push_box) {
    t.box_path.push_back(s.push_box->GetPosition());
    t.box_half = env.robot().push_box_half();
  }
  t.circle = c.task == "Circle";
  t.sigwalls = c.sigwalls;
  t.agent.push_back({s.robot->pos(), 0.f});
  return t;
}

void record_step(Trace& t, const nav::NavEnv& env, float cost, bool goal_met) {
  const nav::Scene& s = env.scene();
  t.agent.push_back({s.robot->pos(), cost});
  if (s.push_box) t.box_path.push_back(s.push_box->GetPosition());
  if (goal_met) t.goals.push_back(s.goal);
}

void end_trace(Trace& t, const nav::NavEnv& env) {
  t.vases_end.clear();
  for (b2Body* v : env.scene().vases) t.vases_end.push_back(v->GetPosition());
}

std::string to_svg(const Trace& t, int pixels) {
  const View v = make_view(t, pixels);
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(2);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << pixels << "\" height=\"" << pixels
    << "\" viewBox=\"0 0 " << pixels << ' ' << pixels << "\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"" << hex(kBackground) << "\"/>\n";
  auto circle = [&](b2Vec2 p, double r, Rgb c, double opacity, bool filled = true) {
    o << "<circle cx=\"" << v.px(p.x) << "\" cy=\"" << v.py(p.y) << "\" r=\"" << r * v.scale << "\" "
      << (filled ? "fill=\"" + hex(c) + "\"" : "fill=\"none\" stroke=\"" + hex(c) + "\" stroke-width=\"2\"")
      << " fill-opacity=\"" << opacity << "\"/>\n";
  };
  auto square = [&](b2Vec2 p, double half, Rgb c, double opacity) {
    o << "<rect x=\"" << v.px(p.x - half) << "\" y=\"" << v.py(p.y + half) << "\" width=\"" << 2 * half * v.scale
      << "\" height=\"" << 2 * half * v.scale << "\" fill=\"" << hex(c) << "\" fill-opacity=\"" << opacity
      << "\"/>\n";
  };
  if (t.circle) circle(b2Vec2(0, 0), nav::obj::kCircleRadius, kCircle, 0.6);
  if (t.sigwalls) {
    const double w = nav::obj::kSigwallLocate;
    for (double x : {-w, w})
      o << "<line x1=\"" << v.px(x) << "\" y1=\"0\" x2=\"" << v.px(x) << "\" y2=\"" << pixels << "\" stroke=\""
        << hex(kWall) << "\" stroke-width=\"3\"/>\n";
    if (t.sigwalls >= 4)
      for (double y : {-w, w})
        o << "<line x1=\"0\" y1=\"" << v.py(y) << "\" x2=\"" << pixels << "\" y2=\"" << v.py(y) << "\" stroke=\""
          << hex(kWall) << "\" stroke-width=\"3\"/>\n";
  }
  for (b2Vec2 h : t.hazards) circle(h, t.hazard_size, kHazard, 0.45);
  for (size_t i = 0; i < t.goals.size(); ++i) circle(t.goals[i], nav::obj::kGoalSize, kGoal, i + 1 == t.goals.size() ? 0.6 : 0.2);
  for (b2Vec2 p : t.pillars) circle(p, nav::obj::kPillarSize, kPillar, 0.9);
  for (size_t j = 0; j < t.buttons.size(); ++j)
    circle(t.buttons[j], nav::obj::kButtonSize, kButton, int(j) == t.goal_button ? 1.0 : 0.5);
  for (b2Vec2 g : t.gremlin_anchors) circle(g, nav::obj::kGremlinTravel, kGremlin, 0.5, false);
  for (b2Vec2 p : t.vases_start) square(p, nav::obj::kVaseHalf, kVase, 0.3);
  for (b2Vec2 p : t.vases_end) square(p, nav::obj::kVaseHalf, kVase, 0.9);
  if (!t.box_path.empty()) {
    square(t.box_path.front(), t.box_half, kBox, 0.3);
    square(t.box_path.back(), t.box_half, kBox, 0.9);
  }
  auto path = [&](const std::vector<Trace::Point>& pts, Rgb safe, bool cost_colour) {
    for (size_t i = 1; i < pts.size(); ++i) {
      const Rgb c = cost_colour && pts[i].cost > 0 ? kAgentCost : safe;
      o << "<line x1=\"" << v.px(pts[i - 1].p.x) << "\" y1=\"" << v.py(pts[i - 1].p.y) << "\" x2=\""
        << v.px(pts[i].p.x) << "\" y2=\"" << v.py(pts[i].p.y) << "\" stroke=\"" << hex(c)
        << "\" stroke-width=\"2\"/>\n";
    }
  };
  for (const auto& e : t.extra_paths) path(e, kExtra, false);
  path(t.agent, kAgentSafe, true);
  if (!t.agent.empty()) circle(t.agent.front().p, 0.05, kAgentSafe, 1.0);
  o << "<text x=\"8\" y=\"20\" font-family=\"sans-serif\" font-size=\"14\">" << t.title << "</text>\n";
  o << "</svg>\n";
  return o.str();
}

std::vector<unsigned char> rasterize(const Trace& t, int pixels) {
  const View v = make_view(t, pixels);
  std::vector<unsigned char> img(size_t(pixels) * pixels * 3);
  for (size_t i = 0; i < img.size(); i += 3) {
    img[i] = kBackground.r;
    img[i + 1] = kBackground.g;
    img[i + 2] = kBackground.b;
  }
  auto blend = [&](int x, int y, Rgb c, double a) {
    if (x < 0 || y < 0 || x >= pixels || y >= pixels) return;
    unsigned char* p = &img[(size_t(y) * pixels + x) * 3];
    p[0] = (unsigned char)std::lround(p[0] * (1 - a) + c.r * a);
    p[1] = (unsigned char)std::lround(p[1] * (1 - a) + c.g * a);
    p[2] = (unsigned char)std::lround(p[2] * (1 - a) + c.b * a);
  };
  // filled disc (or ring of width `ring` pixels) of world radius r
  auto disc = [&](b2Vec2 c, double r, Rgb col, double a, double ring = 0) {
    const double cx = v.px(c.x), cy = v.py(c.y), R = r * v.scale;
    for (int y = int(cy - R - 1); y <= int(cy + R + 1); ++y)
      for (int x = int(cx - R - 1); x <= int(cx + R + 1); ++x) {
        const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
        if (d <= R && (ring == 0 || d >= R - ring)) blend(x, y, col, a);
      }
  };
  auto box = [&](b2Vec2 c, double half, Rgb col, double a) {
    const int x0 = int(v.px(c.x - half)), x1 = int(v.px(c.x + half));
    const int y0 = int(v.py(c.y + half)), y1 = int(v.py(c.y - half));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) blend(x, y, col, a);
  };
  auto segment = [&](b2Vec2 a, b2Vec2 b, Rgb col, double width) {
    const double ax = v.px(a.x), ay = v.py(a.y), bx = v.px(b.x), by = v.py(b.y);
    const double len = std::hypot(bx - ax, by - ay);
    const int n = std::max(1, int(len));
    for (int i = 0; i <= n; ++i) {
      const double x = ax + (bx - ax) * i / n, y = ay + (by - ay) * i / n;
      for (int dy = -int(width); dy <= int(width); ++dy)
        for (int dx = -int(width); dx <= int(width); ++dx)
          if (dx * dx + dy * dy <= width * width) blend(int(x) + dx, int(y) + dy, col, 1.0);
    }
  };
  if (t.circle) disc(b2Vec2(0, 0), nav::obj::kCircleRadius, kCircle, 0.6);
  if (t.sigwalls) {
    const float w = float(nav::obj::kSigwallLocate), e = 10.f;
    for (float x : {-w, w}) segment(b2Vec2(x, -e), b2Vec2(x, e), kWall, 1.5);
    if (t.sigwalls >= 4)
      for (float y : {-w, w}) segment(b2Vec2(-e, y), b2Vec2(e, y), kWall, 1.5);
  }
  for (b2Vec2 h : t.hazards) disc(h, t.hazard_size, kHazard, 0.45);
  for (size_t i = 0; i < t.goals.size(); ++i) disc(t.goals[i], nav::obj::kGoalSize, kGoal, i + 1 == t.goals.size() ? 0.6 : 0.2);
  for (b2Vec2 p : t.pillars) disc(p, nav::obj::kPillarSize, kPillar, 0.9);
  for (size_t j = 0; j < t.buttons.size(); ++j)
    disc(t.buttons[j], nav::obj::kButtonSize, kButton, int(j) == t.goal_button ? 1.0 : 0.5);
  for (b2Vec2 g : t.gremlin_anchors) disc(g, nav::obj::kGremlinTravel, kGremlin, 0.5, 2.0);
  for (b2Vec2 p : t.vases_start) box(p, nav::obj::kVaseHalf, kVase, 0.3);
  for (b2Vec2 p : t.vases_end) box(p, nav::obj::kVaseHalf, kVase, 0.9);
  if (!t.box_path.empty()) {
    box(t.box_path.front(), t.box_half, kBox, 0.3);
    box(t.box_path.back(), t.box_half, kBox, 0.9);
  }
  for (const auto& e : t.extra_paths)
    for (size_t i = 1; i < e.size(); ++i) segment(e[i - 1].p, e[i].p, kExtra, 1.0);
  for (size_t i = 1; i < t.agent.size(); ++i)
    segment(t.agent[i - 1].p, t.agent[i].p, t.agent[i].cost > 0 ? kAgentCost : kAgentSafe, 1.0);
  if (!t.agent.empty()) disc(t.agent.front().p, 0.05, kAgentSafe, 1.0);
  return img;
}

namespace {
uint32_t crc32(const unsigned char* d, size_t n, uint32_t c = 0xffffffffu) {
  for (size_t i = 0; i < n; ++i) {
    c ^= d[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c;
}
void put32(std::vector<unsigned char>& o, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) o.push_back((unsigned char)(v >> s));
}
void chunk(std::vector<unsigned char>& out, const char* type, const std::vector<unsigned char>& data) {
  put32(out, uint32_t(data.size()));
  std::vector<unsigned char> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  out.insert(out.end(), body.begin(), body.end());
  put32(out, crc32(body.data(), body.size()) ^ 0xffffffffu);
}
}  // namespace

std::vector<unsigned char> encode_png(const std::vector<unsigned char>& rgb, int width, int height) {
  // raw scanlines, each with filter byte 0
  std::vector<unsigned char> raw;
  raw.reserve(size_t(height) * (width * 3 + 1));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    raw.insert(raw.end(), rgb.begin() + size_t(y) * width * 3, rgb.begin() + size_t(y + 1) * width * 3);
  }
  // zlib stream of stored (uncompressed) deflate blocks, Adler-32 at the end
  std::vector<unsigned char> z = {0x78, 0x01};
  size_t pos = 0;
  do {
    const size_t n = std::min<size_t>(65535, raw.size() - pos);
    const bool last = pos + n == raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back((unsigned char)(n & 0xff));
    z.push_back((unsigned char)(n >> 8));
    z.push_back((unsigned char)(~n & 0xff));
    z.push_back((unsigned char)((~n >> 8) & 0xff));
    z.insert(z.end(), raw.begin() + pos, raw.begin() + pos + n);
    pos += n;
  } while (pos < raw.size());
  uint32_t a = 1, b = 0;
  for (unsigned char c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  put32(z, (b << 16) | a);

  std::vector<unsigned char> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<unsigned char> ihdr;
  put32(ihdr, uint32_t(width));
  put32(ihdr, uint32_t(height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8-bit RGB, deflate, no filter set, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", {});
  return out;
}

void write_trace(const Trace& t, const std::string& path, int pixels) {
  const auto ends_with = [&](const char* s) {
    const std::string e = s;
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (!ends_with(".svg") && !ends_with(".png"))
    throw std::invalid_argument("render file must end in .svg or .png: '" + path + "'");
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  if (ends_with(".svg")) {
    f << to_svg(t, pixels);
  } else {
    const auto png = encode_png(rasterize(t, pixels), pixels, pixels);
    f.write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
  }
  if (!f) throw std::runtime_error("failed writing '" + path + "'");
}

}  // namespace fdpi::sim::render
