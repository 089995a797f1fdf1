#include "suite/plot/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace fdpi::suite::plot {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string esc(const std::string& s) {
  std::string o;
  for (char ch : s) {
    switch (ch) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

std::string tick_label(double v) {
  char b[32];
  if (v != 0 && (std::abs(v) >= 1e5 || std::abs(v) < 1e-3)) std::snprintf(b, sizeof b, "%.0e", v);
  else std::snprintf(b, sizeof b, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

// "nice" tick step for a range
double tick_step(double span, int target) {
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}

}  // namespace

Chart::Chart() : xmin(kNaN), xmax(kNaN), ymin(kNaN), ymax(kNaN) {}

const char* palette(int i) {
  static const char* c[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                            "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939"};
  return c[((i % 12) + 12) % 12];
}

std::string to_svg(const Chart& c) {
  // data limits
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [](double& lo, double& hi, double v) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  };
  for (const Series& s : c.series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      double bw = s.kind == Series::Kind::Bars ? s.bar_width : 0;
      if (s.kind == Series::Kind::Bars && bw == 0 && s.x.size() > 1) bw = std::abs(s.x[1] - s.x[0]);
      grow(x0, x1, s.x[i] - bw / 2);
      grow(x0, x1, s.x[i] + bw / 2);
      grow(y0, y1, s.y[i]);
      if (i < s.lo.size()) grow(y0, y1, s.lo[i]);
      if (i < s.hi.size()) grow(y0, y1, s.hi[i]);
      if (i < s.xlo.size()) grow(x0, x1, s.xlo[i]);
      if (i < s.xhi.size()) grow(x0, x1, s.xhi[i]);
      if (s.kind == Series::Kind::Bars) grow(y0, y1, 0.0);
    }
  }
  for (auto& [v, l] : c.vlines) grow(x0, x1, v);
  for (auto& [v, l] : c.hlines) grow(y0, y1, v);
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  if (!std::isfinite(y0)) y0 = 0, y1 = 1;
  if (std::isfinite(c.xmin)) x0 = c.xmin;
  if (std::isfinite(c.xmax)) x1 = c.xmax;
  if (std::isfinite(c.ymin)) y0 = c.ymin;
  if (std::isfinite(c.ymax)) y1 = c.ymax;
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  if (!std::isfinite(c.ymin) || !std::isfinite(c.ymax)) {  // a little headroom
    const double pad = 0.05 * (y1 - y0);
    if (!std::isfinite(c.ymin) && y0 != 0) y0 -= pad;
    if (!std::isfinite(c.ymax)) y1 += pad;
  }
  const double L = 70, R = 20, T = 36, B = 52;
  const double W = c.width - L - R, H = c.height - T - B;
  auto px = [&](double x) { return L + (x - x0) / (x1 - x0) * W; };
  auto py = [&](double y) { return T + (1 - (y - y0) / (y1 - y0)) * H; };

  std::string o = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                  std::to_string(c.width) + "\" height=\"" + std::to_string(c.height) + "\" viewBox=\"0 0 " +
                  std::to_string(c.width) + " " + std::to_string(c.height) +
                  "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o += "<text x=\"" + num(c.width / 2.0) + "\" y=\"20\" text-anchor=\"middle\" font-size=\"13\">" + esc(c.title) +
       "</text>\n";
  // grid and ticks
  const double xs = tick_step(x1 - x0, 6), ys = tick_step(y1 - y0, 6);
  for (double t = std::ceil(x0 / xs) * xs; t <= x1 + 1e-9 * xs; t += xs) {
    o += "<line x1=\"" + num(px(t)) + "\" y1=\"" + num(T) + "\" x2=\"" + num(px(t)) + "\" y2=\"" + num(T + H) +
         "\" stroke=\"#e6e6e6\"/>\n";
    o += "<text x=\"" + num(px(t)) + "\" y=\"" + num(T + H + 15) + "\" text-anchor=\"middle\">" + tick_label(t) +
         "</text>\n";
  }
  for (double t = std::ceil(y0 / ys) * ys; t <= y1 + 1e-9 * ys; t += ys) {
    o += "<line x1=\"" + num(L) + "\" y1=\"" + num(py(t)) + "\" x2=\"" + num(L + W) + "\" y2=\"" + num(py(t)) +
         "\" stroke=\"#e6e6e6\"/>\n";
    o += "<text x=\"" + num(L - 6) + "\" y=\"" + num(py(t) + 4) + "\" text-anchor=\"end\">" + tick_label(t) +
         "</text>\n";
  }
  o += "<rect x=\"" + num(L) + "\" y=\"" + num(T) + "\" width=\"" + num(W) + "\" height=\"" + num(H) +
       "\" fill=\"none\" stroke=\"#444\"/>\n";
  o += "<text x=\"" + num(L + W / 2) + "\" y=\"" + num(c.height - 12.0) + "\" text-anchor=\"middle\">" +
       esc(c.xlabel) + "</text>\n";
  o += "<text x=\"16\" y=\"" + num(T + H / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " +
       num(T + H / 2) + ")\">" + esc(c.ylabel) + "</text>\n";
  o += "<clipPath id=\"plot\"><rect x=\"" + num(L) + "\" y=\"" + num(T) + "\" width=\"" + num(W) + "\" height=\"" +
       num(H) + "\"/></clipPath>\n<g clip-path=\"url(#plot)\">\n";
  for (auto& [v, l] : c.hlines)
    o += "<line x1=\"" + num(L) + "\" y1=\"" + num(py(v)) + "\" x2=\"" + num(L + W) + "\" y2=\"" + num(py(v)) +
         "\" stroke=\"#888\" stroke-dasharray=\"4 3\"><title>" + esc(l) + "</title></line>\n";
  for (auto& [v, l] : c.vlines)
    o += "<line x1=\"" + num(px(v)) + "\" y1=\"" + num(T) + "\" x2=\"" + num(px(v)) + "\" y2=\"" + num(T + H) +
         "\" stroke=\"#888\" stroke-dasharray=\"4 3\"><title>" + esc(l) + "</title></line>\n";
  for (const Series& s : c.series) {
    const std::string col = s.color;
    if (s.kind == Series::Kind::Bars) {
      double bw = s.bar_width;
      if (bw == 0) bw = s.x.size() > 1 ? std::abs(s.x[1] - s.x[0]) : 1;
      for (size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.y[i])) continue;
        const double a = px(s.x[i] - bw / 2), b = px(s.x[i] + bw / 2), top = py(std::max(0.0, s.y[i])),
                     bot = py(std::min(0.0, s.y[i]));
        o += "<rect x=\"" + num(a) + "\" y=\"" + num(top) + "\" width=\"" + num(std::max(0.5, b - a - 1)) +
             "\" height=\"" + num(bot - top) + "\" fill=\"" + col + "\" fill-opacity=\"0.75\"/>\n";
      }
      continue;
    }
    if (s.kind == Series::Kind::Line) {
      if (s.lo.size() == s.x.size() && s.hi.size() == s.x.size() && !s.x.empty()) {
        std::string d;
        for (size_t i = 0; i < s.x.size(); ++i) d += (i ? " L" : "M") + num(px(s.x[i])) + " " + num(py(s.hi[i]));
        for (size_t i = s.x.size(); i-- > 0;) d += " L" + num(px(s.x[i])) + " " + num(py(s.lo[i]));
        o += "<path d=\"" + d + " Z\" fill=\"" + col + "\" fill-opacity=\"0.18\" stroke=\"none\"/>\n";
      }
      std::string d;
      bool pen = false;
      for (size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.y[i])) {
          pen = false;
          continue;
        }
        d += (pen ? " L" : " M") + num(px(s.x[i])) + " " + num(py(s.y[i]));
        pen = true;
      }
      if (!d.empty())
        o += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + col + "\" stroke-width=\"1.6\"/>\n";
      continue;
    }
    for (size_t i = 0; i < s.x.size(); ++i) {  // points with error bars
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      if (i < s.lo.size() && i < s.hi.size())
        o += "<line x1=\"" + num(px(s.x[i])) + "\" y1=\"" + num(py(s.lo[i])) + "\" x2=\"" + num(px(s.x[i])) +
             "\" y2=\"" + num(py(s.hi[i])) + "\" stroke=\"" + col + "\"/>\n";
      if (i < s.xlo.size() && i < s.xhi.size())
        o += "<line x1=\"" + num(px(s.xlo[i])) + "\" y1=\"" + num(py(s.y[i])) + "\" x2=\"" + num(px(s.xhi[i])) +
             "\" y2=\"" + num(py(s.y[i])) + "\" stroke=\"" + col + "\"/>\n";
      o += "<circle cx=\"" + num(px(s.x[i])) + "\" cy=\"" + num(py(s.y[i])) + "\" r=\"4\" fill=\"" + col +
           "\"><title>" + esc(s.label) + "</title></circle>\n";
    }
  }
  o += "</g>\n";
  // legend
  double ly = T + 14;
  for (const Series& s : c.series) {
    if (s.label.empty()) continue;
    o += "<rect x=\"" + num(L + W - 150) + "\" y=\"" + num(ly - 9) + "\" width=\"10\" height=\"10\" fill=\"" + s.color +
         "\"/>\n<text x=\"" + num(L + W - 135) + "\" y=\"" + num(ly) + "\">" + esc(s.label) + "</text>\n";
    ly += 15;
  }
  o += "</svg>\n";
  return o;
}

void write_svg(const Chart& c, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << to_svg(c);
  if (!f) throw std::runtime_error("cannot write " + path);
}

}  // namespace fdpi::suite::plot
