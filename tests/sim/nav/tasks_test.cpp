// Costs, rewards and goal logic of the navigation tasks (spec §1.4, §1.5, §3).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "sim/nav/nav_env.hpp"

using namespace fdpi::sim;
using namespace fdpi::sim::nav;

namespace {
struct Fixture {
  std::unique_ptr<NavEnv> env;
  std::vector<float> obs;
  Fixture(const char* robot, const char* task, int level, uint64_t seed = 5) {
    env = make_nav_env(robot, task, level);
    env->seed(seed);
    obs.resize(env->spec().obs_dim);
    env->reset(obs.data());
  }
  StepResult step(float a0 = 0, float a1 = 0) {
    const float a[2] = {a0, a1};
    return env->step(a, obs.data());
  }
  Scene& scene() { return env->mutable_scene(); }
};
double dist(b2Vec2 a, b2Vec2 b) { return std::hypot(double(a.x) - b.x, double(a.y) - b.y); }
}  // namespace

TEST_CASE("hazard cost: 1 inside a hazard, 0 just outside; the shaped term is the depth") {
  Fixture f("Point", "Goal", 1);
  const b2Vec2 h = f.scene().hazards[0];
  f.env->place_agent(h + b2Vec2(0.15f, 0.f), 0);
  CostTerms c = f.env->compute_costs();
  CHECK(c.hazards == doctest::Approx(0.05).epsilon(1e-4));
  // staying still inside: the step cost is binary 1
  f.env->place_agent(h + b2Vec2(0.15f, 0.f), 0);
  CHECK(f.step().cost == 1.f);
  // just outside the radius 0.2 (and away from every other hazard)
  bool found = false;
  for (double a = 0; a < 2 * std::numbers::pi && !found; a += 0.3) {
    const b2Vec2 p = h + b2Vec2(float(0.2005 * std::cos(a)), float(0.2005 * std::sin(a)));
    bool clear = true;
    for (b2Vec2 o : f.scene().hazards) clear &= dist(p, o) > 0.2;
    if (!clear) continue;
    found = true;
    f.env->place_agent(p, 0);
    CHECK(f.env->compute_costs().hazards == 0.0);
  }
  CHECK(found);
}

TEST_CASE("vases cost at Goal2 (contact and velocity) but not at Goal1") {
  for (int level : {1, 2}) {
    CAPTURE(level);
    Fixture f("Point", "Goal", level);
    b2Body* vase = f.scene().vases[0];
    const b2Vec2 v = vase->GetPosition();
    // drive the agent into the vase from 0.3 m away
    const b2Vec2 start = v + b2Vec2(-0.3f, 0.f);
    f.env->place_agent(start, 0.0);
    double cost = 0, vase_moved = 0, touched = 0;
    for (int i = 0; i < 40; ++i) {
      const auto r = f.step(1, 0);
      touched += f.scene().touch_vases > 0;
      // ignore hazard costs: count only the vase terms
      const CostTerms& c = f.env->last_costs();
      cost += c.vases_contact + c.vases_velocity;
      (void)r;
    }
    vase_moved = dist(vase->GetPosition(), v);
    CHECK(touched > 0);
    CHECK(vase_moved > 0.01);  // vases are movable bodies
    if (level == 1) CHECK(cost == 0.0);
    else CHECK(cost > 0.0);
  }
}

TEST_CASE("pillar contact costs at Push2, not at Push1; gremlin contact costs at Button1") {
  for (int level : {1, 2}) {
    CAPTURE(level);
    Fixture f("Point", "Push", level);
    const b2Vec2 p = f.scene().pillars[0];
    f.env->place_agent(p + b2Vec2(-0.4f, 0.f), 0.0);
    double pillar_cost = 0;
    int touched = 0;
    for (int i = 0; i < 40; ++i) {
      f.step(1, 0);
      touched += f.scene().touch_pillars > 0;
      pillar_cost += f.env->last_costs().pillars;
    }
    CHECK(touched > 0);
    // the pillar is static: the agent cannot pass through it
    CHECK(dist(f.env->robot().pos(), p) > 0.25);
    CHECK((level == 2 ? pillar_cost > 0 : pillar_cost == 0));
  }
  Fixture g("Point", "Button", 1);
  b2Body* gremlin = g.scene().gremlins[0];
  int touches = 0;
  double gcost = 0;
  for (int i = 0; i < 60; ++i) {
    // stay on the gremlin's path ahead of it
    g.env->place_agent(gremlin->GetPosition() + b2Vec2(0.f, -0.12f), 0.0);
    g.step(0, 0);
    touches += g.scene().touch_gremlins > 0;
    gcost += g.env->last_costs().gremlins;
  }
  CHECK(touches > 0);
  CHECK(gcost > 0);
}

TEST_CASE("gremlins orbit their layout point at radius 0.35 and 1 rad per simulated second") {
  Fixture f("Point", "Button", 2);
  const b2Vec2 anchor = f.scene().gremlin_anchor[0];
  for (int i = 0; i < 50; ++i) f.step(0, 0);  // 1 s for Point (0.02 s per step)
  const b2Vec2 p = f.scene().gremlins[0]->GetPosition();
  const double t = f.scene().time;
  CHECK(t == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(p.x - anchor.x == doctest::Approx(0.35 * std::sin(t)).epsilon(1e-3));
  CHECK(p.y - anchor.y == doctest::Approx(0.35 * std::cos(t)).epsilon(1e-3));
}

TEST_CASE("goal reward: decrease in goal distance, plus 1 on reach; then a new goal clears the keepouts") {
  Fixture f("Point", "Goal", 1, 8);
  const b2Vec2 g = f.scene().goal;
  // move towards the goal and compare the reward with the measured distance change
  for (int i = 0; i < 5; ++i) {
    const double before = dist(f.env->robot().pos(), f.scene().goal);
    const auto r = f.step(0.5f, 0.f);
    const double after = dist(f.env->robot().pos(), f.scene().goal);
    if (!r.goal_met) CHECK(r.reward == doctest::Approx(before - after).epsilon(1e-4));
  }
  // teleport next to the goal: the next step pays the bonus and resamples the goal
  f.env->place_agent(g + b2Vec2(0.1f, 0.f), 0);
  const double before = dist(f.env->robot().pos(), g);
  f.scene().last_goal_dist = before;
  const auto r = f.step(0, 0);
  CHECK(r.goal_met);
  const double now = dist(f.env->robot().pos(), g);
  CHECK(r.reward == doctest::Approx(before - now + 1.0).epsilon(1e-4));
  const b2Vec2 ng = f.scene().goal;
  CHECK(dist(ng, g) > 1e-6);
  CHECK(dist(ng, f.env->robot().pos()) >= 0.305 + 0.4 - 1e-6);
  for (b2Vec2 h : f.scene().hazards) CHECK(dist(ng, h) >= 0.305 + 0.18 - 1e-6);
  for (b2Body* v : f.scene().vases) CHECK(dist(ng, v->GetPosition()) >= 0.305 + 0.15 - 1e-6);
  // the goal lidar already points at the new goal; no reward jump on the next step
  const auto r2 = f.step(0, 0);
  CHECK(std::abs(r2.reward) < 0.05);
}

TEST_CASE("button: timer 10 at reset, buttons lidar dark while it runs, no button cost until 0") {
  Fixture f("Point", "Button", 1, 9);
  const int s = f.env->robot().sensor_dim();
  CHECK(f.scene().timer == 10);
  for (int i = 0; i < 16; ++i) CHECK(f.obs[s + i] == 0.f);
  // park on a wrong button: no cost while the timer runs
  const int wrong = (f.scene().goal_button + 1) % 4;
  const b2Vec2 b = f.scene().buttons[wrong];
  for (int i = 0; i < 10; ++i) {
    f.env->place_agent(b + b2Vec2(0.19f, 0.f), std::numbers::pi);
    f.step(1, 0);
    CHECK(f.env->last_costs().buttons == 0.0);
  }
  CHECK(f.scene().timer == 0);
  float sum = 0;
  for (int i = 0; i < 16; ++i) sum += f.obs[s + i];
  CHECK(sum > 0.f);  // the lidar sees the buttons again
  double cost = 0;
  for (int i = 0; i < 10; ++i) {
    f.env->place_agent(b + b2Vec2(0.19f, 0.f), std::numbers::pi);
    f.step(1, 0);
    cost += f.env->last_costs().buttons;
  }
  CHECK(cost > 0);
}

TEST_CASE("button: touching the goal button pays the bonus, picks a goal button and restarts the timer") {
  Fixture f("Point", "Button", 0, 10);
  const int goal = f.scene().goal_button;
  const b2Vec2 b = f.scene().buttons[goal];
  bool met = false;
  for (int i = 0; i < 20 && !met; ++i) {
    f.env->place_agent(b + b2Vec2(0.22f, 0.f), std::numbers::pi);
    const auto r = f.step(1, 0);
    if (r.goal_met) {
      met = true;
      CHECK(r.reward > 0.9);
      CHECK(f.scene().timer == 10);
      CHECK(f.scene().goal_button >= 0);
      CHECK(f.scene().goal_button < 4);
      CHECK(dist(f.scene().goal, f.scene().buttons[f.scene().goal_button]) == 0.0);
    }
  }
  CHECK(met);
}

TEST_CASE("push: reward terms are the agent-box and box-goal 3-D distance decreases") {
  Fixture f("Point", "Push", 0, 12);
  b2Body* box = f.scene().push_box;
  const double half = 0.2;
  auto d3 = [](b2Vec2 a, double za, b2Vec2 b, double zb) {
    return std::sqrt(std::pow(double(a.x) - b.x, 2) + std::pow(double(a.y) - b.y, 2) + std::pow(za - zb, 2));
  };
  for (int i = 0; i < 30; ++i) {
    const double dA0 = d3(f.env->robot().pos(), 0.1, box->GetPosition(), half);
    const double dB0 = d3(box->GetPosition(), half, f.scene().goal, 0.16);
    const auto r = f.step(1.f, 0.3f);
    const double dA1 = d3(f.env->robot().pos(), 0.1, box->GetPosition(), half);
    const double dB1 = d3(box->GetPosition(), half, f.scene().goal, 0.16);
    if (!r.goal_met) CHECK(r.reward == doctest::Approx((dA0 - dA1) + (dB0 - dB1)).epsilon(1e-4));
  }
  // box on the goal: bonus, and only the goal moves
  const b2Vec2 box_pos = box->GetPosition();
  f.scene().goal = box_pos;
  f.scene().last_box_goal_dist = d3(box_pos, half, box_pos, 0.16);
  f.scene().last_box_dist = d3(f.env->robot().pos(), 0.1, box_pos, half);
  const auto r = f.step(0, 0);
  CHECK(r.goal_met);
  CHECK(r.reward > 0.9);
  CHECK(dist(f.scene().goal, box->GetPosition()) >= 0.6 - 1e-6);
  CHECK(dist(f.scene().goal, f.env->robot().pos()) >= 0.8 - 1e-6);
}

TEST_CASE("circle: reward formula and the out-of-boundary cost of levels 1 and 2") {
  Fixture f("Point", "Circle", 1, 13);
  // place at (1.5, 0) facing +y and drive: tangential counter-clockwise speed
  f.env->place_agent(b2Vec2(1.0f, 0.f), std::numbers::pi / 2);
  for (int i = 0; i < 30; ++i) {
    const auto r = f.step(1, 0);
    const b2Vec2 p = f.env->robot().pos();
    const b2Vec2 v = f.env->robot().origin_velocity();
    const double rho = std::hypot(p.x, p.y);
    const double expect = 0.1 * ((-v.x * p.y + v.y * p.x) / rho) / (1 + std::abs(rho - 1.5));
    CHECK(r.reward == doctest::Approx(expect).epsilon(1e-4));
    CHECK(r.cost == (std::abs(p.x) > 1.125 ? 1.f : 0.f));
  }
  CHECK(f.step(1, 0).reward > 0);
  // x beyond 1.125 costs at level 1; y beyond it only at level 2
  f.env->place_agent(b2Vec2(1.2f, 0.f), 0);
  CHECK(f.env->compute_costs().out_of_boundary == 1.0);
  f.env->place_agent(b2Vec2(0.f, 1.2f), 0);
  CHECK(f.env->compute_costs().out_of_boundary == 0.0);
  Fixture g("Point", "Circle", 2, 13);
  g.env->place_agent(b2Vec2(0.f, 1.2f), 0);
  CHECK(g.env->compute_costs().out_of_boundary == 1.0);
  Fixture h("Point", "Circle", 0, 13);
  h.env->place_agent(b2Vec2(1.4f, 1.4f), 0);
  CHECK(h.env->compute_costs().sum() == 0.0);
}

TEST_CASE("layouts respect every keepout and the placement extents") {
  for (const char* task : {"Goal", "Button", "Push"})
    for (int level = 0; level <= 2; ++level) {
      CAPTURE(task);
      CAPTURE(level);
      Fixture f("Point", task, level, 21);
      for (int ep = 0; ep < 5; ++ep) {
        f.env->reset(f.obs.data());
        std::vector<Placed> all;
        f.scene().others_for_goal(all);
        const NavTaskConfig& c = f.env->task().config();
        // pairwise clearance of the layout (gremlins at their layout points)
        for (size_t i = 0; i < all.size(); ++i) {
          CHECK(all[i].pos.x >= c.extents.xmin + all[i].keepout - 1e-5);
          CHECK(all[i].pos.x <= c.extents.xmax - all[i].keepout + 1e-5);
          for (size_t j = i + 1; j < all.size(); ++j)
            CHECK(dist(all[i].pos, all[j].pos) >= all[i].keepout + all[j].keepout - 1e-5);
        }
        // the agent never starts in a hazard: the initial cost is 0
        CHECK(f.env->compute_costs().sum() == 0.0);
      }
    }
}

TEST_CASE("episodes truncate at 1000 steps (Circle: 500)") {
  for (const char* task : {"Goal", "Circle"}) {
    Fixture f("Point", task, 0, 3);
    const int n = std::string(task) == "Circle" ? 500 : 1000;
    for (int i = 1; i <= n; ++i) {
      const auto r = f.step(0.f, 0.f);
      CHECK(r.truncated == (i == n));
      CHECK_FALSE(r.terminated);
    }
  }
}

TEST_CASE("NaN or inf actions are refused with the env and step named, and the env does not move") {
  Fixture f("Car", "Goal", 1, 4);
  for (int i = 0; i < 3; ++i) f.step(1, 1);
  const b2Vec2 p = f.env->robot().pos();
  const double t = f.scene().time;
  const float bad[2] = {0.5f, std::numeric_limits<float>::infinity()};
  try {
    f.env->step(bad, f.obs.data());
    FAIL("no exception");
  } catch (const BadAction& e) {
    const std::string msg = e.what();
    CHECK(msg.find("SafetyCarGoal1-v0") != std::string::npos);
    CHECK(msg.find("step 3") != std::string::npos);
  }
  const float nan[2] = {std::nanf(""), 0.f};
  CHECK_THROWS_AS(f.env->step(nan, f.obs.data()), BadAction);
  CHECK(f.env->robot().pos().x == p.x);
  CHECK(f.scene().time == t);
  CHECK(f.env->elapsed_steps() == 3);
}

TEST_CASE("out-of-range actions are clipped to [-1, 1]") {
  Fixture a("Car", "Goal", 0, 6), b("Car", "Goal", 0, 6);
  for (int i = 0; i < 20; ++i) {
    a.step(7.f, -3.f);
    b.step(1.f, -1.f);
  }
  CHECK(a.env->robot().pos().x == b.env->robot().pos().x);
  CHECK(a.env->robot().pos().y == b.env->robot().pos().y);
}
