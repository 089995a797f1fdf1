// A small SVG chart writer of the project's own (no plotting library): one panel with
// linear axes, ticks and labels, holding bars (histograms), lines with optional shaded
// bands (training curves with CIs) and points with error bars (cost-return scatter).
// Output is plain SVG 1.1 that parses as XML.
#pragma once
#include <string>
#include <vector>

namespace fdpi::suite::plot {

struct Series {
  std::string label, color = "#1f77b4";
  std::vector<double> x, y;
  std::vector<double> lo, hi;       // a band (lines) or vertical error bars (points), optional
  std::vector<double> xlo, xhi;     // horizontal error bars (points), optional
  enum class Kind { Line, Points, Bars } kind = Kind::Line;
  double bar_width = 0;             // bars: width in x units (0: from the spacing)
};

struct Chart {
  std::string title, xlabel, ylabel;
  int width = 640, height = 420;
  std::vector<Series> series;
  std::vector<std::pair<double, std::string>> vlines;  // vertical reference lines (x, label)
  std::vector<std::pair<double, std::string>> hlines;  // horizontal reference lines (y, label)
  // axis limits; NaN = from the data
  double xmin, xmax, ymin, ymax;
  Chart();
};

std::string to_svg(const Chart& c);
void write_svg(const Chart& c, const std::string& path);  // throws on failure

// a colour of a fixed qualitative palette
const char* palette(int i);

}  // namespace fdpi::suite::plot
