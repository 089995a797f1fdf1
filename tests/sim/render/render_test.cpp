// Rendering: the PNG encoder's checksums against known values; SVG content.
#include <doctest/doctest.h>

#include <vector>

#include "sim/nav/nav_env.hpp"
#include "sim/render/render.hpp"

using namespace fdpi::sim;

TEST_CASE("PNG: signature, IHDR fields, and the IEND chunk's CRC 0xAE426082") {
  std::vector<unsigned char> rgb(2 * 3 * 3, 128);
  const auto png = render::encode_png(rgb, 2, 3);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i) CHECK(png[i] == sig[i]);
  // IHDR: length 13, width 2, height 3, depth 8, colour type 2
  CHECK(png[11] == 13);
  CHECK(png[19] == 2);
  CHECK(png[23] == 3);
  CHECK(png[24] == 8);
  CHECK(png[25] == 2);
  // the last 12 bytes are the IEND chunk with its fixed CRC
  const size_t n = png.size();
  const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  for (int i = 0; i < 12; ++i) CHECK(png[n - 12 + i] == iend[i]);
}

TEST_CASE("an episode trace draws the hazards, the goal and the trajectory") {
  auto env = nav::make_nav_env("Point", "Goal", 1);
  env->seed(1);
  std::vector<float> obs(env->spec().obs_dim);
  env->reset(obs.data());
  auto t = render::begin_trace(*env);
  const float a[2] = {1, 0.2f};
  for (int i = 0; i < 100; ++i) {
    const auto r = env->step(a, obs.data());
    render::record_step(t, *env, r.cost, r.goal_met);
  }
  render::end_trace(t, *env);
  const std::string svg = render::to_svg(t);
  size_t circles = 0;
  for (size_t p = svg.find("<circle"); p != std::string::npos; p = svg.find("<circle", p + 1)) ++circles;
  CHECK(circles >= 8 + 1 + 1);  // 8 hazards, the goal, the start marker
  size_t lines = 0;
  for (size_t p = svg.find("<line"); p != std::string::npos; p = svg.find("<line", p + 1)) ++lines;
  CHECK(lines == 100);
  // the raster has the hazard colour somewhere
  const auto img = render::rasterize(t, 200);
  bool blue = false;
  for (size_t i = 0; i + 2 < img.size(); i += 3) blue |= img[i + 2] > img[i] + 60;
  CHECK(blue);
  CHECK_THROWS(render::write_trace(t, "/tmp/nope.jpg"));
}
