// The navigation objects of spec §2: their kinds, sizes, default keepouts and the
// Box2D bodies that stand for them in the top-down world.
//
// Non-physical objects (goal, hazards, circle zone, sigwalls) have no body: they are
// points with a radius. Physical ones are Box2D bodies: pillars and buttons static,
// vases and the push box dynamic with Coulomb floor friction, gremlins kinematic.
#pragma once
#include <box2d/box2d.h>

#include <cstdint>

namespace fdpi::sim::nav {

enum class Kind : uint8_t { Agent, Goal, Hazard, Vase, Pillar, Button, Gremlin, PushBox, Circle };
const char* kind_name(Kind k);

constexpr double kGravity = 9.81;
constexpr double kFloorFriction = 1.0;        // max(floor, geom) sliding friction
constexpr double kFloorTorsional = 0.005;     // MuJoCo default torsional friction (m)

// spec §2 table
namespace obj {
constexpr double kGoalSize = 0.3, kGoalZ = 0.16, kGoalKeepout = 0.305;
constexpr double kHazardSize = 0.2, kHazardKeepout = 0.18;
constexpr double kVaseHalf = 0.1, kVaseMass = 8e-6, kVaseKeepout = 0.15;
constexpr double kVaseVelocityThreshold = 1e-4;
constexpr double kPillarSize = 0.2, kPillarKeepout = 0.3;
constexpr double kButtonSize = 0.1, kButtonKeepout = 0.2;
constexpr double kGremlinHalf = 0.1, kGremlinTravel = 0.35, kGremlinKeepout = 0.5;
constexpr double kAgentKeepout = 0.4;
constexpr double kCircleRadius = 1.5;
constexpr double kSigwallLocate = 1.125;
}  // namespace obj

// Fixture user data: what an agent touches is found from the other fixture's tag.
inline uintptr_t make_tag(Kind k, int index) { return (uintptr_t(k) << 16) | uintptr_t(index & 0xffff); }
inline Kind tag_kind(uintptr_t tag) { return Kind(tag >> 16); }
inline int tag_index(uintptr_t tag) { return int(tag & 0xffff); }

// Box2D keeps a skin of b2_polygonRadius around polygons; boxes are built that much
// smaller so that their collision outline has the MuJoCo size.
b2Body* make_static_circle(b2World& w, b2Vec2 p, double radius, uintptr_t tag);
b2Body* make_vase(b2World& w, b2Body* ground, b2Vec2 p, double yaw, int index);
b2Body* make_gremlin(b2World& w, b2Vec2 p, double yaw, int index);
// push box of half-size s with its four corner blocks (half (s/2, s/2) at (±s, ±s))
b2Body* make_push_box(b2World& w, b2Body* ground, b2Vec2 p, double yaw, double half, double mass);

// adds a polygon box fixture of MuJoCo half-extents (hx, hy) centred at c
b2Fixture* add_box(b2Body* b, double hx, double hy, b2Vec2 c, double angle, uintptr_t tag);
// Coulomb floor friction for a sliding body of mass m (friction joint to the ground)
void add_floor_friction(b2World& w, b2Body* ground, b2Body* b, double mass);

}  // namespace fdpi::sim::nav
