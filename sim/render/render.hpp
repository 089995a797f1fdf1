// Top-down drawing of a navigation episode (the paper's Figure 5): hazards, goal(s),
// vases, pillars, buttons, gremlins, push box, circle zone and sigwalls, and the agent's
// trajectory coloured by step cost. Written as SVG or PNG (no external libraries).
#pragma once
#include <box2d/box2d.h>

#include <string>
#include <vector>

#include "sim/nav/nav_env.hpp"

namespace fdpi::sim::render {

struct Trace {
  std::string title;
  nav::Extents extents{-2, -2, 2, 2};   // drawn area (the task extents plus a margin)
  double hazard_size = 0.2;
  std::vector<b2Vec2> hazards, pillars, buttons, gremlin_anchors;
  int goal_button = -1;
  std::vector<b2Vec2> goals;            // every goal of the episode, in order
  std::vector<b2Vec2> vases_start, vases_end;
  std::vector<b2Vec2> box_path;         // push box centre per step
  double box_half = 0;
  bool circle = false;
  int sigwalls = 0;
  struct Point {
    b2Vec2 p;
    float cost;
  };
  std::vector<Point> agent;             // agent position per step and its step cost
  std::vector<std::vector<Point>> extra_paths;  // further trajectories (e.g. a dual policy)
};

// Snapshot of the scene at reset (objects), to which the caller appends each step.
Trace begin_trace(const nav::NavEnv& env);
void record_step(Trace& t, const nav::NavEnv& env, float cost, bool goal_met);
void end_trace(Trace& t, const nav::NavEnv& env);

std::string to_svg(const Trace& t, int pixels = 640);
// RGB image, row-major, 3 bytes per pixel
std::vector<unsigned char> rasterize(const Trace& t, int pixels);
// PNG file bytes of an RGB image
std::vector<unsigned char> encode_png(const std::vector<unsigned char>& rgb, int width, int height);
// writes the trace as .svg or .png by the file's extension; throws on failure
void write_trace(const Trace& t, const std::string& path, int pixels = 640);

}  // namespace fdpi::sim::render
