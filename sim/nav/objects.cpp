#include "sim/nav/objects.hpp"

#include <algorithm>

namespace fdpi::sim::nav {

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Agent: return "agent";
    case Kind::Goal: return "goal";
    case Kind::Hazard: return "hazards";
    case Kind::Vase: return "vases";
    case Kind::Pillar: return "pillars";
    case Kind::Button: return "buttons";
    case Kind::Gremlin: return "gremlins";
    case Kind::PushBox: return "push_box";
    case Kind::Circle: return "circle";
  }
  return "?";
}

b2Fixture* add_box(b2Body* b, double hx, double hy, b2Vec2 c, double angle, uintptr_t tag) {
  b2PolygonShape shape;
  const float skin = b2_polygonRadius;
  shape.SetAsBox(std::max(float(hx) - skin, 0.25f * float(hx)), std::max(float(hy) - skin, 0.25f * float(hy)),
                 c, float(angle));
  b2FixtureDef fd;
  fd.shape = &shape;
  fd.density = 0.f;  // masses are set explicitly from the MuJoCo models
  fd.friction = float(kFloorFriction);
  fd.restitution = 0.f;
  fd.userData.pointer = tag;
  return b->CreateFixture(&fd);
}

b2Body* make_static_circle(b2World& w, b2Vec2 p, double radius, uintptr_t tag) {
  b2BodyDef bd;
  bd.type = b2_staticBody;
  bd.position = p;
  b2Body* b = w.CreateBody(&bd);
  b2CircleShape shape;
  shape.m_radius = float(radius);
  b2FixtureDef fd;
  fd.shape = &shape;
  fd.friction = float(kFloorFriction);
  fd.userData.pointer = tag;
  b->CreateFixture(&fd);
  return b;
}

void add_floor_friction(b2World& w, b2Body* ground, b2Body* b, double mass) {
  b2FrictionJointDef jd;
  jd.Initialize(ground, b, b->GetWorldCenter());
  jd.maxForce = float(kFloorFriction * mass * kGravity);
  // torsional friction: MuJoCo's torsional coefficient (a length) times the normal force
  jd.maxTorque = float(kFloorTorsional * mass * kGravity);
  jd.collideConnected = false;
  w.CreateJoint(&jd);
}

// a box body of half-size `half`, uniform mass `mass`
static void set_box_mass(b2Body* b, double half, double mass) {
  b2MassData md;
  md.mass = float(mass);
  md.center = b2Vec2(0.f, 0.f);
  md.I = float(mass * (2 * half) * (2 * half) / 6.0);  // (a² + b²)/12 with a = b = 2·half
  b->SetMassData(&md);
}

b2Body* make_vase(b2World& w, b2Body* ground, b2Vec2 p, double yaw, int index) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = p;
  bd.angle = float(yaw);
  bd.allowSleep = true;
  b2Body* b = w.CreateBody(&bd);
  add_box(b, obj::kVaseHalf, obj::kVaseHalf, b2Vec2(0, 0), 0, make_tag(Kind::Vase, index));
  set_box_mass(b, obj::kVaseHalf, obj::kVaseMass);
  add_floor_friction(w, ground, b, obj::kVaseMass);
  return b;
}

b2Body* make_gremlin(b2World& w, b2Vec2 p, double yaw, int index) {
  b2BodyDef bd;
  bd.type = b2_kinematicBody;  // follows its mocap target exactly (the weld, made rigid)
  bd.position = p;
  bd.angle = float(yaw);
  bd.allowSleep = false;
  b2Body* b = w.CreateBody(&bd);
  add_box(b, obj::kGremlinHalf, obj::kGremlinHalf, b2Vec2(0, 0), 0, make_tag(Kind::Gremlin, index));
  return b;
}

b2Body* make_push_box(b2World& w, b2Body* ground, b2Vec2 p, double yaw, double half, double mass) {
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  bd.position = p;
  bd.angle = float(yaw);
  bd.allowSleep = true;
  b2Body* b = w.CreateBody(&bd);
  const uintptr_t tag = make_tag(Kind::PushBox, 0);
  add_box(b, half, half, b2Vec2(0, 0), 0, tag);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      add_box(b, half / 2, half / 2, b2Vec2(float(sx * half), float(sy * half)), 0, tag);
  // inertia (derived): cube plus four corner blocks, MuJoCo counting overlaps twice
  const double v_cube = 8 * half * half * half, v_corner = 2 * half * half * half;
  const double rho = mass / (v_cube + 4 * v_corner);
  const double m_c = rho * v_cube, m_k = rho * v_corner;
  const double I = m_c * (8 * half * half) / 12 + 4 * (m_k * (2 * half * half) / 12 + m_k * 2 * half * half);
  b2MassData md;
  md.mass = float(mass);
  md.center = b2Vec2(0, 0);
  md.I = float(I);
  b->SetMassData(&md);
  add_floor_friction(w, ground, b, mass);
  return b;
}

}  // namespace fdpi::sim::nav
