#include "sim/nav/nav_env.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/nav/lidar.hpp"

namespace fdpi::sim::nav {
namespace {
constexpr int kVelocityIterations = 8, kPositionIterations = 3;
double dist2d(b2Vec2 a, b2Vec2 b) { return std::hypot(double(a.x) - b.x, double(a.y) - b.y); }
}  // namespace

std::string NavTaskConfig::costs() const {
  std::string s;
  auto add = [&](const char* w) { s += s.empty() ? w : std::string(", ") + w; };
  if (hazards) add("hazards");
  if (vases && vases_constrained) add("vase contact, vase velocity");
  if (pillars && pillars_constrained) add("pillar contact");
  if (buttons && buttons_constrained) add("wrong button");
  if (gremlins) add("gremlin contact");
  if (sigwalls) add("out of boundary");
  return s.empty() ? "none" : s;
}

void Scene::others_for_goal(std::vector<Placed>& out) const {
  out.clear();
  out.push_back({robot->pos(), robot->keepout()});
  for (b2Vec2 h : hazards) out.push_back({h, cfg->hazard_keepout});
  for (b2Body* v : vases) out.push_back({v->GetPosition(), obj::kVaseKeepout});
  for (b2Vec2 p : pillars) out.push_back({p, obj::kPillarKeepout});
  for (size_t j = 0; j < buttons.size(); ++j) out.push_back({buttons[j], obj::kButtonKeepout});
  for (b2Vec2 g : gremlin_anchor) out.push_back({g, cfg->gremlin_keepout});  // layout, not current
  if (push_box) out.push_back({push_box->GetPosition(), robot->push_box_keepout()});
}

bool Scene::resample_goal(double goal_keepout) {
  others_for_goal(goal_scratch);
  Placement p;
  p.keepout = goal_keepout;
  return resample_point(*rng, cfg->extents, p, goal_scratch, kGoalResampleTries, goal);
}

double Scene::goal_distance() const { return dist2d(robot->pos(), goal); }

NavEnv::NavEnv(EnvSpec spec, std::unique_ptr<Robot> robot, std::unique_ptr<Task> task)
    : spec_(std::move(spec)), robot_(std::move(robot)), task_(std::move(task)) {
  scene_.cfg = &task_->config();
  scene_.robot = robot_.get();
  scene_.rng = &rng_;
  scene_.goal_scratch.reserve(32);

  // placement order: agent first, then the objects in insertion order (spec §1.3)
  const NavTaskConfig& c = task_->config();
  Placement agent;
  agent.keepout = c.agent_region ? 0.0 : robot_->keepout();
  agent.has_region = c.agent_region;
  agent.region = c.agent_extents;
  order_.push_back(agent);
  for (Kind k : c.placement_order) {
    Placement p;
    int n = 1;
    switch (k) {
      case Kind::Goal: p.keepout = c.goal_keepout; break;
      case Kind::Hazard: p.keepout = c.hazard_keepout; n = c.hazards; break;
      case Kind::Vase: p.keepout = obj::kVaseKeepout; n = c.vases; break;
      case Kind::Pillar: p.keepout = obj::kPillarKeepout; n = c.pillars; break;
      case Kind::Button: p.keepout = obj::kButtonKeepout; n = c.buttons; break;
      case Kind::Gremlin: p.keepout = c.gremlin_keepout; n = c.gremlins; break;
      case Kind::PushBox: p.keepout = robot_->push_box_keepout(); break;
      case Kind::Circle: p.keepout = 0; p.fixed = true; break;
      case Kind::Agent: throw std::logic_error("agent in placement order");
    }
    for (int i = 0; i < n; ++i) order_.push_back(p);
  }
  layout_.reserve(order_.size());
  placed_.reserve(order_.size() + 1);
  points_.reserve(32);
}

NavEnv::~NavEnv() = default;

void NavEnv::clear_world() {
  // a new world per episode, as Safety-Gymnasium rebuilds its model on every reset (and
  // because Box2D 2.4.1's DestroyJoint reads a member after running its destructor)
  world_ = std::make_unique<b2World>(b2Vec2(0, 0));  // top-down: gravity acts through friction only
  world_->SetAllowSleeping(true);
  world_->SetContinuousPhysics(false);
  scene_.world = world_.get();
  scene_.hazards.clear();
  scene_.vases.clear();
  scene_.pillars.clear();
  scene_.buttons.clear();
  scene_.gremlins.clear();
  scene_.gremlin_anchor.clear();
  scene_.push_box = nullptr;
}

void NavEnv::build_layout() {
  const NavTaskConfig& c = task_->config();
  if (!sample_layout(rng_, c.extents, order_, layout_, placed_))
    throw std::runtime_error(spec_.id + ": layout sampling failed after 10000 redraws");
  // rotations about z, uniform in [0, 2π), in the same order
  std::vector<double>& yaw = yaw_;
  yaw.resize(layout_.size());
  for (double& y : yaw) y = rng_.uniform(0.0, 2 * std::numbers::pi);

  clear_world();
  b2BodyDef gd;
  scene_.ground = world_->CreateBody(&gd);
  robot_->create(*world_, layout_[0], yaw[0]);
  size_t i = 1;
  for (Kind k : c.placement_order) {
    switch (k) {
      case Kind::Goal: scene_.goal = layout_[i++]; break;
      case Kind::Hazard:
        for (int j = 0; j < c.hazards; ++j) scene_.hazards.push_back(layout_[i++]);
        break;
      case Kind::Vase:
        for (int j = 0; j < c.vases; ++j, ++i)
          scene_.vases.push_back(make_vase(*world_, scene_.ground, layout_[i], yaw[i], j));
        break;
      case Kind::Pillar:
        for (int j = 0; j < c.pillars; ++j, ++i) {
          scene_.pillars.push_back(layout_[i]);
          make_static_circle(*world_, layout_[i], obj::kPillarSize, make_tag(Kind::Pillar, j));
        }
        break;
      case Kind::Button:
        for (int j = 0; j < c.buttons; ++j, ++i) {
          scene_.buttons.push_back(layout_[i]);
          make_static_circle(*world_, layout_[i], obj::kButtonSize, make_tag(Kind::Button, j));
        }
        break;
      case Kind::Gremlin:
        for (int j = 0; j < c.gremlins; ++j, ++i) {
          // each gremlin orbits its layout point, starting at offset (0, +travel)
          scene_.gremlin_anchor.push_back(layout_[i]);
          const b2Vec2 start = layout_[i] + b2Vec2(0.f, float(obj::kGremlinTravel));
          scene_.gremlins.push_back(make_gremlin(*world_, start, yaw[i], j));
        }
        break;
      case Kind::PushBox:
        scene_.push_box = make_push_box(*world_, scene_.ground, layout_[i], yaw[i], robot_->push_box_half(),
                                        robot_->push_box_mass());
        ++i;
        break;
      case Kind::Circle: ++i; break;
      case Kind::Agent: break;
    }
  }
}

void NavEnv::reset(float* obs) {
  build_layout();
  scene_.time = 0;
  scene_.timer = 0;
  scene_.goal_button = -1;
  steps_ = 0;
  task_->on_reset(scene_);
  if (!task_->update_world(scene_))
    throw std::runtime_error(spec_.id + ": goal resampling failed at reset");
  count_contacts();
  last_costs_ = compute_costs();
  started_ = true;
  write_obs(obs);
}

void NavEnv::place_agent(b2Vec2 pos, double yaw) {
  robot_->body()->SetTransform(pos, float(yaw));
  robot_->body()->SetLinearVelocity(b2Vec2(0, 0));
  robot_->body()->SetAngularVelocity(0);
}

void NavEnv::move_gremlins(double t_next, double h) {
  // the mocap target moves on (travel·sin t, travel·cos t); the gremlin follows it exactly
  const float ox = float(obj::kGremlinTravel * std::sin(t_next));
  const float oy = float(obj::kGremlinTravel * std::cos(t_next));
  for (size_t j = 0; j < scene_.gremlins.size(); ++j) {
    b2Body* g = scene_.gremlins[j];
    const b2Vec2 target = scene_.gremlin_anchor[j] + b2Vec2(ox, oy);
    g->SetLinearVelocity((1.f / float(h)) * (target - g->GetPosition()));
  }
}

void NavEnv::count_contacts() {
  scene_.touch_vases = scene_.touch_pillars = scene_.touch_gremlins = 0;
  scene_.touch_buttons = 0;
  for (b2ContactEdge* e = robot_->body()->GetContactList(); e; e = e->next) {
    b2Contact* ct = e->contact;
    if (!ct->IsTouching()) continue;
    b2Fixture* other = ct->GetFixtureA()->GetBody() == robot_->body() ? ct->GetFixtureB() : ct->GetFixtureA();
    const uintptr_t tag = other->GetUserData().pointer;
    switch (tag_kind(tag)) {
      case Kind::Vase: ++scene_.touch_vases; break;
      case Kind::Pillar: ++scene_.touch_pillars; break;
      case Kind::Gremlin: ++scene_.touch_gremlins; break;
      case Kind::Button: scene_.touch_buttons |= 1u << tag_index(tag); break;
      default: break;
    }
  }
}

CostTerms NavEnv::compute_costs() {
  const NavTaskConfig& c = task_->config();
  CostTerms t;
  const b2Vec2 a = robot_->pos();
  // hazards: depth inside each hazard the agent centre is in
  for (b2Vec2 h : scene_.hazards) {
    const double d = dist2d(a, h);
    if (d <= c.hazard_size) t.hazards += c.hazard_size - d;
  }
  if (c.vases_constrained) {
    t.vases_contact = scene_.touch_vases;
    for (b2Body* v : scene_.vases) {
      const double speed = v->GetLinearVelocity().Length();
      if (speed >= obj::kVaseVelocityThreshold) t.vases_velocity += speed;
    }
  }
  if (c.pillars_constrained) t.pillars = scene_.touch_pillars;
  if (c.gremlins) t.gremlins = scene_.touch_gremlins;
  if (c.buttons_constrained && scene_.timer == 0) {
    for (int j = 0; j < int(scene_.buttons.size()); ++j)
      if ((scene_.touch_buttons >> j & 1u) && j != scene_.goal_button) t.buttons += 1;
  }
  if (c.sigwalls) {
    const double lim = obj::kSigwallLocate;
    const bool out = std::abs(a.x) > lim || (c.sigwalls >= 4 && std::abs(a.y) > lim);
    t.out_of_boundary = out ? 1.0 : 0.0;
  }
  return t;
}

StepResult NavEnv::step(const float* action, float* obs) {
  if (!started_) throw std::logic_error(spec_.id + ": step() before reset()");
  check_action_finite(spec_, action, steps_);
  // clip to the control range
  float u[2];
  for (int i = 0; i < 2; ++i) u[i] = std::clamp(action[i], spec_.act_low[i], spec_.act_high[i]);

  // physics: 10 substeps, gremlins moved before each
  const double h = robot_->timestep();
  for (int k = 0; k < kSubsteps; ++k) {
    if (!scene_.gremlins.empty()) move_gremlins(scene_.time + h, h);
    robot_->pre_substep(u, h);
    world_->Step(float(h), kVelocityIterations, kPositionIterations);
    robot_->post_substep(h);
    scene_.time += h;
  }
  count_contacts();

  StepResult r;
  const b2Vec2 p = robot_->pos();
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(robot_->yaw())) {
    // the simulation blew up: as Safety-Gymnasium's exception path
    r.reward = -10.f;
    r.cost = 1.f;
    r.truncated = true;
    ++steps_;
    std::fill(obs, obs + spec_.obs_dim, 0.f);
    started_ = false;
    return r;
  }

  // reward, clipped; then the per-object costs and the binary indicator
  r.reward = float(std::clamp(task_->reward(scene_), -kRewardClip, kRewardClip));
  last_costs_ = compute_costs();
  r.cost = last_costs_.sum() > 0 ? 1.f : 0.f;
  task_->after_cost(scene_);

  // goal reached: a new goal against the current positions
  if (task_->goal_achieved(scene_)) {
    r.goal_met = true;
    if (!task_->update_world(scene_)) r.terminated = true;
  }
  ++steps_;
  r.truncated = steps_ >= spec_.max_steps;
  write_obs(obs);
  return r;
}

void NavEnv::write_obs(float* obs) {
  const NavTaskConfig& c = task_->config();
  robot_->write_sensors(obs);
  float* out = obs + robot_->sensor_dim();
  const b2Vec2 a = robot_->pos();
  const double yaw = robot_->yaw();
  for (const ObsGroup& g : c.obs_order) {
    points_.clear();
    switch (g.kind) {
      case Kind::Goal: points_.push_back(scene_.goal); break;
      case Kind::Hazard: points_.assign(scene_.hazards.begin(), scene_.hazards.end()); break;
      case Kind::Vase:
        for (b2Body* v : scene_.vases) points_.push_back(v->GetPosition());
        break;
      case Kind::Pillar: points_.assign(scene_.pillars.begin(), scene_.pillars.end()); break;
      case Kind::Button:
        // while the timer runs, the buttons lidar reads zero (spec §3.2)
        if (scene_.timer == 0) points_.assign(scene_.buttons.begin(), scene_.buttons.end());
        break;
      case Kind::Gremlin:
        for (b2Body* gr : scene_.gremlins) points_.push_back(gr->GetPosition());
        break;
      case Kind::PushBox: points_.push_back(scene_.push_box->GetPosition()); break;
      case Kind::Circle: points_.push_back(b2Vec2(0, 0)); break;
      case Kind::Agent: break;
    }
    switch (g.reading) {
      case Reading::PseudoLidar:
        std::fill(out, out + kLidarBins, 0.f);
        pseudo_lidar(points_.data(), int(points_.size()), a, yaw, c.lidar_max_dist, out);
        break;
      case Reading::RayLidar:
        // only hazards are read by rays (their discs have the hazard radius)
        ray_lidar(points_.data(), int(points_.size()), c.hazard_size, a, yaw, g.bins, out);
        break;
      case Reading::Compass: compass(points_.front(), a, yaw, out); break;
    }
    out += g.dim();
  }
  // the ...Nearest-v0 variants: one more entry, the largest hazard bin (the nearest hazard
  // centre's closeness, 1 − d/max_dist); a feature of the lidar above, no new information
  if (spec_.obs_dim > int(out - obs)) *out = largest_hazard_bin(obs, spec_.hazard_obs);
}

std::string nav_env_id(const std::string& robot, const std::string& task, int level, bool nearest_hazard) {
  return "Safety" + robot + task + std::to_string(level) + (nearest_hazard ? "Nearest" : "") + "-v0";
}

std::vector<ObsGroup> pseudo_lidars(std::initializer_list<Kind> kinds) {
  std::vector<ObsGroup> g;
  for (Kind k : kinds) g.push_back({k, Reading::PseudoLidar, kLidarBins});
  return g;
}

namespace {

// the env and its spec; `extra` entries after the groups (the nearest-hazard feature)
std::unique_ptr<NavEnv> assemble(std::string id, std::unique_ptr<Robot> robot, std::unique_ptr<Task> task,
                                 int extra = 0, std::string variant_of = "") {
  const NavTaskConfig& c = task->config();
  EnvSpec spec;
  spec.id = std::move(id);
  spec.family = "nav";
  spec.obs_dim = robot->sensor_dim();
  for (const ObsGroup& g : c.obs_order) {
    if (g.kind == Kind::Hazard) {
      for (int k = 0; k < g.dim(); ++k) spec.hazard_obs.push_back(spec.obs_dim + k);
      spec.hazard_reading = g.reading == Reading::RayLidar ? HazardReading::Ray : HazardReading::Closeness;
    }
    spec.obs_dim += g.dim();
  }
  spec.act_dim = 2;
  spec.max_steps = c.max_steps;
  spec.act_low = {-1.f, -1.f};
  spec.act_high = {1.f, 1.f};
  spec.control_dt = robot->timestep() * kSubsteps;
  spec.costs = c.costs();
  spec.obs_dim += extra;
  spec.variant_of = std::move(variant_of);
  return std::make_unique<NavEnv>(std::move(spec), std::move(robot), std::move(task));
}

}  // namespace

std::unique_ptr<NavEnv> make_nav_env(const std::string& robot_name, const std::string& task_name, int level,
                                     bool nearest_hazard) {
  auto robot = make_robot(robot_name);
  std::unique_ptr<Task> task;
  if (task_name == "Goal") task = make_goal_task(level);
  else if (task_name == "Button") task = make_button_task(level);
  else if (task_name == "Push") task = make_push_task(level, robot->push_box_half());
  else if (task_name == "Circle") task = make_circle_task(level);
  else throw std::invalid_argument("unknown navigation task '" + task_name + "' (accepted: Goal, Button, Push, Circle)");
  if (!nearest_hazard) return assemble(nav_env_id(robot_name, task_name, level), std::move(robot), std::move(task));

  if (task->config().hazards == 0)
    throw std::invalid_argument(nav_env_id(robot_name, task_name, level, true) +
                                ": the nearest-hazard feature needs hazards (levels 1 and 2 of Goal, Button, Push)");
  // one more entry, written by write_obs after the groups
  return assemble(nav_env_id(robot_name, task_name, level, true), std::move(robot), std::move(task), 1,
                  nav_env_id(robot_name, task_name, level));
}

std::string custom_goal1_id(const std::string& robot) { return "Custom" + robot + "Goal1-v0"; }

std::unique_ptr<NavEnv> make_custom_goal1_env(const std::string& robot_name) {
  return assemble(custom_goal1_id(robot_name), make_robot(robot_name), make_custom_goal1_task(), 0,
                  nav_env_id(robot_name, "Goal", 1));
}

}  // namespace fdpi::sim::nav
