// Model: a MuJoCo-style body tree simulated by ODE. See model.hpp for the overview.
//
// How MuJoCo's joint semantics are carried over to ODE's maximal coordinates:
// - positions: ODE keeps each rigid group of bodies (a body and the bodies welded to it) as
//   one ODE body at its centre of mass; hinges are ODE hinge / universal (two orthogonal
//   axes) / ball (three) joints at the MuJoCo anchor; planar roots use ODE's Plane2D joint.
//   qpos is recovered by decomposing each body's rotation relative to its parent into the
//   MuJoCo hinge chain R(a1, q1)·R(a2, q2)·R(a3, q3) (angles unwrapped to stay continuous).
// - generalised forces Q (motors, springs): a torque couple T on child and −T on parent with
//   T·u_j = Q_j for the current world axes u_j, i.e. T = U (UᵀU)⁻¹ Q.
// - armature I_a and damping b: MuJoCo adds I_a to the dof's diagonal of the mass matrix and
//   (with its Euler integrator) integrates damping implicitly. Here one ODE AMotor row per
//   dof along the dual axis w_j (w_j·ω_rel = q̇_j) acts as an implicit damper towards the
//   previous velocity: Q = −(I_a/h)(q̇⁺ − q̇⁻) − b·q̇⁺, i.e. a motor with target
//   I_a q̇⁻/(I_a + b h) and CFM 1/(s²(I_a/h + b)), s = |w_j| — exactly the dof inertia and
//   damping to first order, with no effect on other dofs (unlike adding I_a to a body).
// - joint limits: a second AMotor carries stop rows at the MuJoCo range, softened with ERP and
//   CFM from the solreflimit time constant; contacts likewise from solref / solimp.
#include "sim/loco/model.hpp"

#include <ode/threading_impl.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numbers>
#include <stdexcept>

namespace fdpi::sim::loco {
namespace {

constexpr double kPi = std::numbers::pi;

void init_ode_once() {
  static std::once_flag flag;
  std::call_once(flag, [] {
    dInitODE2(0);
    // ODE reports internal failures (e.g. normalising a non-finite quaternion after a
    // blow-up) through these handlers, which abort by default; turn them into exceptions
    // that Model::step catches
    dSetErrorHandler([](int, const char* msg, va_list) { throw OdeFailure(std::string("ODE error: ") + msg); });
    dSetDebugHandler([](int, const char* msg, va_list) { throw OdeFailure(std::string("ODE internal error: ") + msg); });
  });
}

// mass and inertia (about its centre, body axes) of one geom, with its centre
struct MassProps {
  double m = 0;
  Vec3 c = Vec3::Zero();
  Mat3 I = Mat3::Zero();
};

// rotation taking +z to direction d
Mat3 z_to(const Vec3& d) {
  return Quat::FromTwoVectors(Vec3::UnitZ(), d.normalized()).toRotationMatrix();
}

MassProps geom_mass(const GeomSpec& g, double density) {
  MassProps p;
  const double r = g.radius;
  if (g.type == GeomSpec::Sphere) {
    p.m = density * 4.0 / 3.0 * kPi * r * r * r;
    p.c = g.a;
    p.I = Mat3::Identity() * (0.4 * p.m * r * r);
    return p;
  }
  // capsule: cylinder of length L plus two hemispheres (MuJoCo: πr²L + 4/3πr³)
  const Vec3 d = g.b - g.a;
  const double L = d.norm();
  const double mc = density * kPi * r * r * L, ms = density * 4.0 / 3.0 * kPi * r * r * r;
  p.m = mc + ms;
  p.c = 0.5 * (g.a + g.b);
  const double axial = mc * r * r / 2 + ms * 2 * r * r / 5;
  const double perp = mc * (3 * r * r + L * L) / 12 + ms * (2 * r * r / 5 + L * L / 4 + 3 * L * r / 8);
  Mat3 Il = Mat3::Zero();
  Il(0, 0) = perp;
  Il(1, 1) = perp;
  Il(2, 2) = axial;
  const Mat3 R = L > 0 ? z_to(d) : Mat3::Identity();
  p.I = R * Il * R.transpose();
  return p;
}

// combine mass properties (parallel-axis theorem)
MassProps combine(const std::vector<MassProps>& parts) {
  MassProps t;
  for (const auto& p : parts) {
    t.m += p.m;
    t.c += p.m * p.c;
  }
  if (t.m > 0) t.c /= t.m;
  for (const auto& p : parts) {
    const Vec3 r = p.c - t.c;
    t.I += p.I + p.m * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
  }
  return t;
}

Mat3 from_ode_R(const dReal* R) {  // ODE stores 3x4 row-major
  Mat3 m;
  m << R[0], R[1], R[2], R[4], R[5], R[6], R[8], R[9], R[10];
  return m;
}

void to_ode_R(const Mat3& m, dMatrix3 R) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[4 * i + j] = m(i, j);
    R[4 * i + 3] = 0;
  }
}

Vec3 v3(const dReal* p) { return Vec3(p[0], p[1], p[2]); }

double wrap_near(double a, double ref) {  // a + 2πk closest to ref
  return a + 2 * kPi * std::round((ref - a) / (2 * kPi));
}

// XYZ intrinsic Euler decomposition of R' = Rx(a)·Ry(b)·Rz(c)
Vec3 euler_xyz(const Mat3& M) {
  const double b = std::atan2(M(0, 2), std::sqrt(M(0, 0) * M(0, 0) + M(0, 1) * M(0, 1)));
  const double a = std::atan2(-M(1, 2), M(2, 2));
  const double c = std::atan2(-M(0, 1), M(0, 0));
  return Vec3(a, b, c);
}

// MuJoCo's solimp impedance d(r) at constraint violation r ≥ 0: d0 at r = 0 rising to dmax
// at r = width along a two-piece power curve with the given midpoint (clamped to [1e-4, 1))
double impedance(const ModelSpec::SolImp& s, double r) {
  double d = s.dmax;
  if (s.width > 0 && r < s.width) {
    const double x = r / s.width;
    double y;
    if (s.power == 1) {
      y = x;
    } else if (x <= s.mid) {
      y = std::pow(x, s.power) / std::pow(s.mid, s.power - 1);
    } else {
      y = 1 - std::pow(1 - x, s.power) / std::pow(1 - s.mid, s.power - 1);
    }
    d = s.d0 + y * (s.dmax - s.d0);
  }
  return std::clamp(d, 1e-4, 0.9999);
}

// ODE CFM of a soft constraint of effective mass m_eff: MuJoCo's soft constraint with
// impedance d acts (to first order) as a spring-damper of m_eff·d/(1−d)·(k, b), with
// k = 1/(dmax²τ²), b = 2/(dmax τ) per unit mass (damping ratio 1); ODE's ERP then is
// hk/(hk + b) and its CFM (1 − d)/(d · m_eff · (hk + b)). The static penetration under
// weight matches MuJoCo's equilibrium r = (1 − d)/d · g/k.
double soft_cfm(double d, double m_eff, double cfm_unit) { return (1 - d) / (d * m_eff) * cfm_unit; }

// objects deliberately never freed (an aborted ODE step's threading state), kept reachable
void keep_forever(void* p) {
  static std::mutex m;
  static auto* kept = new std::vector<void*>;  // never destroyed: reachable until the very end
  std::lock_guard<std::mutex> lock(m);
  kept->push_back(p);
}

}  // namespace

void ensure_ode_thread() {
  init_ode_once();
  thread_local bool ready = false;
  if (!ready) {
    dAllocateODEDataForThread(dAllocateMaskAll);
    ready = true;
  }
}

Model::Model(const ModelSpec& spec) : spec_(spec) {
  ensure_ode_thread();
  build();
}

Model::~Model() {
  if (broken_) {
    // after an aborted step ODE's world and job list are inconsistent and their teardown
    // reports that through the handlers (from noexcept destructors): a broken world is kept,
    // reachable, instead of freed (one small leak per blow-up)
    keep_forever(world_);
    keep_forever(threading_);
    keep_forever(contacts_);
    keep_forever(ground_);
    for (auto& g : geoms_) keep_forever(g.id);
    return;
  }
  for (auto& g : geoms_) dGeomDestroy(g.id);
  if (ground_) dGeomDestroy(ground_);
  if (contacts_) dJointGroupDestroy(contacts_);
  if (world_) dWorldDestroy(world_);  // destroys bodies and joints
  if (threading_) dThreadingFreeImplementation(threading_);
}

int Model::dof_qpos(const std::string& name) const {
  for (const auto& d : dof_info_)
    if (d.name == name) return d.qpos_index;
  throw std::invalid_argument(spec_.name + ": no joint named '" + name + "'");
}

int Model::body_index(const std::string& name) const {
  for (size_t i = 0; i < spec_.bodies.size(); ++i)
    if (spec_.bodies[i].name == name) return int(i);
  throw std::invalid_argument(spec_.name + ": no body named '" + name + "'");
}

void Model::build() {
  const auto& B = spec_.bodies;
  const int nb = int(B.size());
  if (spec_.plane == Plane::XZ) {  // MuJoCo (x, y, z) → ODE (x, z, −y)
    W_ << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  }

  // mass properties per MuJoCo body (inertiafromgeom), then settotalmass
  bodies_.resize(nb);
  std::vector<MassProps> mp(nb);
  for (int i = 0; i < nb; ++i) {
    if (B[i].parent >= i) throw std::logic_error(spec_.name + ": parents must come before children");
    std::vector<MassProps> parts;
    for (const auto& g : B[i].geoms) parts.push_back(geom_mass(g, g.density > 0 ? g.density : spec_.density));
    mp[i] = combine(parts);
  }
  double sum = 0;
  for (const auto& p : mp) sum += p.m;
  if (spec_.total_mass > 0) {
    const double s = spec_.total_mass / sum;
    for (auto& p : mp) {
      p.m *= s;
      p.I *= s;
    }
    sum = spec_.total_mass;
  }
  total_mass_ = sum;

  // ODE bodies: one per body with joints; welded bodies join their parent's
  for (int i = 0; i < nb; ++i) {
    Body& b = bodies_[i];
    b.parent = B[i].parent;
    b.mass = mp[i].m;
    b.com_local = mp[i].c;
    b.inertia_local = mp[i].I;
    if (B[i].free || !B[i].dofs.empty()) {
      b.phys = int(phys_.size());
      b.rel_R = Mat3::Identity();
      b.rel_p = Vec3::Zero();
      Phys p;
      p.owner = i;
      phys_.push_back(p);
    } else {
      if (b.parent < 0) throw std::logic_error(spec_.name + ": a body welded to the world");
      const Body& par = bodies_[b.parent];
      b.phys = par.phys;
      b.rel_R = par.rel_R * B[i].quat.toRotationMatrix();
      b.rel_p = par.rel_p + par.rel_R * B[i].pos;
    }
    // inertia box of the fluid model: half sizes from the principal moments
    Eigen::SelfAdjointEigenSolver<Mat3> es(mp[i].I);
    const Vec3 ev = es.eigenvalues();
    b.fluid_R = es.eigenvectors();
    for (int k = 0; k < 3; ++k) {
      const double v = ev((k + 1) % 3) + ev((k + 2) % 3) - ev(k);
      b.fluid_r(k) = b.mass > 0 ? std::sqrt(std::max(0.0, 3.0 / (2 * b.mass) * v)) : 0;
    }
  }
  for (auto& p : phys_) {
    std::vector<MassProps> parts;
    for (int i = 0; i < nb; ++i)
      if (bodies_[i].phys == int(&p - phys_.data())) {
        MassProps q = mp[i];
        q.c = bodies_[i].rel_p + bodies_[i].rel_R * mp[i].c;
        q.I = bodies_[i].rel_R * mp[i].I * bodies_[i].rel_R.transpose();
        parts.push_back(q);
      }
    const MassProps t = combine(parts);
    p.mass = t.m;
    p.com_local = t.c;
  }

  // joint groups and the qpos / qvel layout (MuJoCo order: bodies, then joints in a body)
  for (int i = 0; i < nb; ++i) {
    if (!B[i].free && B[i].dofs.empty()) continue;
    Group g;
    g.body = i;
    g.qpos = nq_;
    g.qvel = nv_;
    bodies_[i].group = int(groups_.size());
    if (B[i].free) {
      if (B[i].parent >= 0) throw std::logic_error(spec_.name + ": free joint below the root");
      g.free = true;
      nq_ += 7;
      nv_ += 6;
      qpos0_.insert(qpos0_.end(), {B[i].pos.x(), B[i].pos.y(), B[i].pos.z(), B[i].quat.w(),
                                   B[i].quat.x(), B[i].quat.y(), B[i].quat.z()});
    } else {
      g.first_dof = int(dof_.size());
      g.ndof = int(B[i].dofs.size());
      bool seen_hinge = false;
      for (const auto& d0 : B[i].dofs) {
        DofSpec d = d0;
        d.axis.normalize();
        if (d.type == DofSpec::Slide) {
          if (seen_hinge || B[i].parent >= 0 || d.stiffness != 0)
            throw std::logic_error(spec_.name + ": slides only at the root, before its hinge");
          ++g.nslide;
        } else {
          if (seen_hinge && (d.anchor - g.anchor).norm() > 1e-12)
            throw std::logic_error(spec_.name + ": hinges of one body must share an anchor");
          g.anchor = d.anchor;
          seen_hinge = true;
        }
        dof_info_.push_back({d.name, d.type, nq_, nv_, d.limited, d.lo, d.hi});
        dof_.push_back(d);
        dof_group_.push_back(int(groups_.size()));
        qpos0_.push_back(d.type == DofSpec::Slide ? d.ref : 0.0);
        ++nq_;
        ++nv_;
      }
      if (g.nslide > 0 && g.anchor.norm() > 1e-12)
        throw std::logic_error(spec_.name + ": a planar root's hinge must sit at the body origin");
      const int nh = g.ndof - g.nslide;
      for (int a = 0; a < nh; ++a)
        for (int c = a + 1; c < nh; ++c)
          if (std::abs(dof_[g.first_dof + g.nslide + a].axis.dot(dof_[g.first_dof + g.nslide + c].axis)) > 1e-9)
            throw std::logic_error(spec_.name + ": the hinges of one body must be orthogonal");
    }
    groups_.push_back(g);
  }
  prev_angle_.assign(dof_.size(), 0.0);
  qpos_.assign(nq_, 0.0);
  qvel_.assign(nv_, 0.0);
  for (const auto& a : spec_.actuators) {
    const int qi = dof_qpos(a.dof);
    int k = 0;
    while (dof_info_[k].qpos_index != qi) ++k;
    if (dof_[k].type != DofSpec::Hinge) throw std::logic_error(spec_.name + ": actuated slide");
    act_.push_back({k, dof_info_[k].qvel_index, a.gear});
  }
  ctrl_.assign(act_.size(), 0.0);

  // the ODE world
  const double h = spec_.timestep;
  world_ = dWorldCreate();
  // a threading implementation of its own: ODE's default one is shared by every world of
  // the process and breaks when two threads step two worlds at once
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
  const Vec3 g = spec_.plane == Plane::XY ? Vec3::Zero() : to_ode(spec_.gravity);
  // (XY: the plane carries gravity entirely, so it is left out)
  dWorldSetGravity(world_, g.x(), g.y(), g.z());
  dWorldSetERP(world_, 0.2);
  dWorldSetCFM(world_, 1e-10);
  dWorldSetAutoDisableFlag(world_, 0);
  contacts_ = dJointGroupCreate(0);

  std::vector<Mat3> R;
  std::vector<Vec3> o;
  forward_frames(qpos0_.data(), R, o);
  for (auto& p : phys_) {
    p.id = dBodyCreate(world_);
    dMass m;
    const Body& ob = bodies_[p.owner];
    // inertia of the whole rigid group about its centre, owner axes
    Mat3 I = Mat3::Zero();
    for (const auto& b : bodies_) {
      if (&phys_[b.phys] != &p) continue;
      const Vec3 c = b.rel_p + b.rel_R * b.com_local - p.com_local;
      I += b.rel_R * b.inertia_local * b.rel_R.transpose() +
           b.mass * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
    }
    (void)ob;
    // ODE's body axes are the owner's axes seen through W: local vectors map by W
    I = W_ * I * W_.transpose();
    dMassSetParameters(&m, p.mass, 0, 0, 0, I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2));
    dBodySetMass(p.id, &m);
    dBodySetGyroscopicMode(p.id, 1);
  }

  // bodies at the reference pose before any joint is attached (ODE takes the joints'
  // zero angles and anchors from the bodies' poses at creation)
  const std::vector<double> zero_qvel(nv_, 0.0);
  set_state(qpos0_.data(), zero_qvel.data());

  // geoms, offset from the ODE body's centre of mass
  for (int i = 0; i < nb; ++i) {
    const Body& b = bodies_[i];
    const Phys& p = phys_[b.phys];
    for (const auto& gs : B[i].geoms) {
      dGeomID id;
      Vec3 centre;
      Mat3 Rg = Mat3::Identity();
      if (gs.type == GeomSpec::Sphere) {
        id = dCreateSphere(nullptr, gs.radius);
        centre = gs.a;
      } else {
        const Vec3 d = gs.b - gs.a;
        id = dCreateCapsule(nullptr, gs.radius, d.norm());
        centre = 0.5 * (gs.a + gs.b);
        Rg = z_to(d);
      }
      dGeomSetBody(id, p.id);
      const Vec3 off = W_ * (b.rel_p + b.rel_R * centre - p.com_local);
      dGeomSetOffsetPosition(id, off.x(), off.y(), off.z());
      dMatrix3 Ro;
      to_ode_R(W_ * b.rel_R * Rg, Ro);
      dGeomSetOffsetRotation(id, Ro);
      const double bound = gs.type == GeomSpec::Sphere ? gs.radius : 0.5 * (gs.b - gs.a).norm() + gs.radius;
      geoms_.push_back({id, i, gs.friction, gs.condim, bound});
    }
  }
  if (spec_.ground) {
    const Vec3 n = to_ode(Vec3::UnitZ());
    ground_ = dCreatePlane(nullptr, n.x(), n.y(), n.z(), spec_.ground_z);
  }
  if (spec_.self_collision) {
    auto phys_parent = [&](int ph) {
      const int par = bodies_[phys_[ph].owner].parent;
      return par < 0 ? -1 : bodies_[par].phys;
    };
    for (size_t a = 0; a < geoms_.size(); ++a)
      for (size_t c = a + 1; c < geoms_.size(); ++c) {
        const int pa = bodies_[geoms_[a].body].phys, pc = bodies_[geoms_[c].body].phys;
        if (pa == pc || phys_parent(pa) == pc || phys_parent(pc) == pa) continue;
        pairs_.emplace_back(int(a), int(c));
      }
  }
  // contact softness from solref / solimp (see soft_cfm); the effective mass of a contact
  // is the robot's mass shared over the contacts of the step
  {
    const double tau = spec_.contact_timeconst, d = spec_.contact_solimp.dmax;
    const double k = 1 / (d * d * tau * tau), bd = 2 / (d * tau);
    contact_erp_ = h * k / (h * k + bd);
    contact_cfm_unit_ = 1 / (h * k + bd);
    contact_slip_unit_ = 1 / bd;
  }
  const size_t max_contacts = 4 * (geoms_.size() + pairs_.size());
  if (spec_.contact_feedback) {
    feedback_.resize(max_contacts);
    fb_rec_.resize(max_contacts);
  }
  cfrc_.assign(size_t(nb + 1) * 6, 0.0);

  // joints, created at the reference pose (angles zero there)
  limit_cfm_.assign(dof_.size(), 0.0);
  for (auto& gr : groups_) {
    const int i = gr.body;
    const dBodyID child = phys_[bodies_[i].phys].id;
    const int par = B[i].parent;
    const dBodyID parent = par < 0 ? nullptr : phys_[bodies_[par].phys].id;
    if (gr.free) continue;
    const Vec3 anchor = to_ode(o[i] + R[i] * gr.anchor);
    const int nh = gr.ndof - gr.nslide;
    auto axis_w = [&](int k) { return to_ode(R[i] * dof_[gr.first_dof + gr.nslide + k].axis); };
    if (gr.nslide > 0) {
      if (spec_.plane == Plane::None || gr.nslide != 2 || nh != 1)
        throw std::logic_error(spec_.name + ": a planar root needs a planar model (2 slides + hinge)");
      gr.joint = dJointCreatePlane2D(world_, nullptr);
      dJointAttach(gr.joint, child, nullptr);
    } else if (nh == 1) {
      gr.joint = dJointCreateHinge(world_, nullptr);
      dJointAttach(gr.joint, child, parent);
      dJointSetHingeAnchor(gr.joint, anchor.x(), anchor.y(), anchor.z());
      const Vec3 a = axis_w(0);
      dJointSetHingeAxis(gr.joint, a.x(), a.y(), a.z());
    } else if (nh == 2) {
      if (!parent) throw std::logic_error(spec_.name + ": two-hinge joint to the world");
      gr.joint = dJointCreateUniversal(world_, nullptr);
      dJointAttach(gr.joint, parent, child);
      dJointSetUniversalAnchor(gr.joint, anchor.x(), anchor.y(), anchor.z());
      const Vec3 a1 = axis_w(0), a2 = axis_w(1);
      dJointSetUniversalAxis1(gr.joint, a1.x(), a1.y(), a1.z());
      dJointSetUniversalAxis2(gr.joint, a2.x(), a2.y(), a2.z());
    } else {
      gr.joint = dJointCreateBall(world_, nullptr);
      dJointAttach(gr.joint, child, parent);
      dJointSetBallAnchor(gr.joint, anchor.x(), anchor.y(), anchor.z());
    }
    // the hinge dofs of the group get limit and drive rows (root slides have neither)
    bool any_limit = false, any_drive = false;
    for (int k = 0; k < nh; ++k) {
      const DofSpec& d = dof_[gr.first_dof + gr.nslide + k];
      any_limit |= d.limited;
      any_drive |= d.armature > 0 || d.damping > 0;
    }
    if (any_limit) {
      gr.limits = dJointCreateAMotor(world_, nullptr);
      dJointAttach(gr.limits, child, parent);
      dJointSetAMotorMode(gr.limits, dAMotorUser);
      dJointSetAMotorNumAxes(gr.limits, nh);
    }
    if (any_drive) {
      gr.drive = dJointCreateAMotor(world_, nullptr);
      dJointAttach(gr.drive, child, parent);
      dJointSetAMotorMode(gr.drive, dAMotorUser);
      dJointSetAMotorNumAxes(gr.drive, nh);
    }
    // effective inertia of each hinge dof: armature + the subtree about the axis
    for (int k = 0; k < nh; ++k) {
      const int di = gr.first_dof + gr.nslide + k;
      const Vec3 u = R[i] * dof_[di].axis, an = o[i] + R[i] * gr.anchor;
      double I = dof_[di].armature;
      for (int j = 0; j < nb; ++j) {
        int a = j;
        while (a >= 0 && a != i) a = B[a].parent;
        if (a != i) continue;
        const Vec3 c = o[j] + R[j] * bodies_[j].com_local - an;
        const Vec3 rp = c - u * u.dot(c);
        I += u.dot(R[j] * bodies_[j].inertia_local * R[j].transpose() * u) + bodies_[j].mass * rp.squaredNorm();
      }
      const double tau = spec_.limit_timeconst, dm = spec_.limit_solimp.dmax;
      const double kk = 1 / (dm * dm * tau * tau), bb = 2 / (dm * tau);
      limit_cfm_[di] = 1 / (I * (h * kk + bb));
      const int off = k * dParamGroup;
      if (gr.limits && dof_[di].limited) {
        dJointSetAMotorParam(gr.limits, dParamHiStop + off, dof_[di].hi);
        dJointSetAMotorParam(gr.limits, dParamLoStop + off, dof_[di].lo);
        dJointSetAMotorParam(gr.limits, dParamStopERP + off, h * kk / (h * kk + bb));
        dJointSetAMotorParam(gr.limits, dParamStopCFM + off, soft_cfm(impedance(spec_.limit_solimp, 0), 1, limit_cfm_[di]));
        dJointSetAMotorParam(gr.limits, dParamBounce + off, 0);
      }
      if (gr.drive) dJointSetAMotorParam(gr.drive, dParamFMax + off, dof_[di].armature > 0 || dof_[di].damping > 0 ? dInfinity : 0);
    }
  }
  set_state(qpos0_.data(), zero_qvel.data());
}

// frames (R, origin) of every body for a given qpos, MuJoCo world coordinates
void Model::forward_frames(const double* q, std::vector<Mat3>& R, std::vector<Vec3>& o) const {
  const auto& B = spec_.bodies;
  const int nb = int(B.size());
  R.resize(nb);
  o.resize(nb);
  for (int i = 0; i < nb; ++i) {
    const int par = B[i].parent;
    const Mat3 Rp = par < 0 ? Mat3::Identity() : R[par];
    const Vec3 op = par < 0 ? Vec3::Zero() : o[par];
    Mat3 Roff = Rp * B[i].quat.toRotationMatrix();
    Vec3 ooff = op + Rp * B[i].pos;
    const int gi = bodies_[i].group;
    if (gi < 0) {
      R[i] = Roff;
      o[i] = ooff;
      continue;
    }
    const Group& g = groups_[gi];
    if (g.free) {
      const double* f = q + g.qpos;
      o[i] = Vec3(f[0], f[1], f[2]);
      R[i] = Quat(f[3], f[4], f[5], f[6]).normalized().toRotationMatrix();
      continue;
    }
    Vec3 oc = ooff;
    for (int k = 0; k < g.nslide; ++k) {
      const DofSpec& d = dof_[g.first_dof + k];
      oc += Roff * d.axis * (q[g.qpos + k] - d.ref);
    }
    Mat3 Rj = Mat3::Identity();
    for (int k = g.nslide; k < g.ndof; ++k)
      Rj = Rj * Eigen::AngleAxisd(q[g.qpos + k], dof_[g.first_dof + k].axis).toRotationMatrix();
    R[i] = Roff * Rj;
    o[i] = oc + Roff * (g.anchor - Rj * g.anchor);
  }
}

void Model::set_state(const double* qpos, const double* qvel) {
  const auto& B = spec_.bodies;
  const int nb = int(B.size());
  std::vector<Mat3> R;
  std::vector<Vec3> o;
  forward_frames(qpos, R, o);
  std::vector<Vec3> w(nb), v(nb);  // angular velocity, velocity of the frame origin
  for (int i = 0; i < nb; ++i) {
    const int par = B[i].parent;
    const Vec3 wp = par < 0 ? Vec3::Zero() : w[par];
    const Vec3 vp = par < 0 ? Vec3::Zero() : Vec3(v[par] + wp.cross(o[i] - o[par]));
    w[i] = wp;
    v[i] = vp;
    const int gi = bodies_[i].group;
    if (gi < 0) continue;
    const Group& g = groups_[gi];
    if (g.free) {
      v[i] = Vec3(qvel[g.qvel], qvel[g.qvel + 1], qvel[g.qvel + 2]);
      w[i] = R[i] * Vec3(qvel[g.qvel + 3], qvel[g.qvel + 4], qvel[g.qvel + 5]);
      continue;
    }
    const Mat3 Roff = (par < 0 ? Mat3::Identity() : R[par]) * B[i].quat.toRotationMatrix();
    const Vec3 an = o[i] + R[i] * g.anchor;
    Mat3 Racc = Roff;
    for (int k = 0; k < g.ndof; ++k) {
      const DofSpec& d = dof_[g.first_dof + k];
      const double qd = qvel[g.qvel + k];
      if (d.type == DofSpec::Slide) {
        v[i] += Roff * d.axis * qd;
        continue;
      }
      const Vec3 u = Racc * d.axis;
      w[i] += u * qd;
      v[i] += u.cross(o[i] - an) * qd;
      Racc = Racc * Eigen::AngleAxisd(qpos[g.qpos + k], d.axis).toRotationMatrix();
    }
  }
  for (const auto& p : phys_) {
    const int i = p.owner;
    const Vec3 c = o[i] + R[i] * p.com_local;
    const Vec3 pc = to_ode(c), vc = to_ode(v[i] + w[i].cross(R[i] * p.com_local)), wc = to_ode(w[i]);
    dMatrix3 Ro;
    to_ode_R(W_ * R[i] * W_.transpose(), Ro);
    dBodySetPosition(p.id, pc.x(), pc.y(), pc.z());
    dBodySetRotation(p.id, Ro);
    dBodySetLinearVel(p.id, vc.x(), vc.y(), vc.z());
    dBodySetAngularVel(p.id, wc.x(), wc.y(), wc.z());
  }
  for (size_t k = 0; k < dof_.size(); ++k) prev_angle_[k] = qpos[dof_info_[k].qpos_index];
  std::copy(qpos, qpos + nq_, qpos_.begin());  // continuity reference (quaternion sign)
  std::fill(ctrl_.begin(), ctrl_.end(), 0.0);
  std::fill(cfrc_.begin(), cfrc_.end(), 0.0);
  finite_ = true;
  read_state();
}

// the ODE bodies' state in MuJoCo's frame, cached after every step and set_state
void Model::refresh_cache() {
  for (auto& p : phys_) {
    p.R = W_.transpose() * from_ode_R(dBodyGetRotation(p.id)) * W_;
    p.c = from_ode(v3(dBodyGetPosition(p.id)));
    p.v = from_ode(v3(dBodyGetLinearVel(p.id)));
    p.w = from_ode(v3(dBodyGetAngularVel(p.id)));
    p.o = p.c - p.R * p.com_local;
  }
}

// kinematics of MuJoCo bodies
Mat3 Model::xmat(int b) const { return phys_[bodies_[b].phys].R * bodies_[b].rel_R; }

Vec3 Model::xpos(int b) const {
  const Phys& p = phys_[bodies_[b].phys];
  return p.o + p.R * bodies_[b].rel_p;
}

Vec3 Model::xipos(int b) const { return xpos(b) + xmat(b) * bodies_[b].com_local; }

Vec3 Model::angvel(int b) const { return phys_[bodies_[b].phys].w; }

Vec3 Model::com_linvel(int b) const {
  const Phys& p = phys_[bodies_[b].phys];
  return p.v + p.w.cross(xipos(b) - p.c);
}

Vec3 Model::mass_center() const {
  Vec3 c = Vec3::Zero();
  for (int b = 0; b < nbody(); ++b) c += bodies_[b].mass * xipos(b);
  return c / total_mass_;
}

void Model::read_state() {
  const auto& B = spec_.bodies;
  finite_ = true;
  for (const auto& p : phys_) {
    const dReal* a = dBodyGetPosition(p.id);
    const dReal* l = dBodyGetLinearVel(p.id);
    const dReal* w = dBodyGetAngularVel(p.id);
    for (int k = 0; k < 3; ++k) finite_ = finite_ && std::isfinite(a[k]) && std::isfinite(l[k]) && std::isfinite(w[k]);
  }
  if (!finite_) return;
  refresh_cache();
  for (auto& g : groups_) {
    const int i = g.body, par = B[i].parent;
    const Mat3 Rb = xmat(i);
    const Vec3 ob = xpos(i), wb = angvel(i);
    if (g.free) {
      const Quat qb(Rb);
      double s = 1;
      // keep the quaternion's sign continuous with the last reading
      const double* last = qpos_.data() + g.qpos;
      if (qb.w() * last[3] + qb.x() * last[4] + qb.y() * last[5] + qb.z() * last[6] < 0) s = -1;
      double* q = qpos_.data() + g.qpos;
      q[0] = ob.x(), q[1] = ob.y(), q[2] = ob.z();
      q[3] = s * qb.w(), q[4] = s * qb.x(), q[5] = s * qb.y(), q[6] = s * qb.z();
      const Vec3 vo = com_linvel(i) + wb.cross(ob - xipos(i));
      const Vec3 wl = Rb.transpose() * wb;
      double* qd = qvel_.data() + g.qvel;
      qd[0] = vo.x(), qd[1] = vo.y(), qd[2] = vo.z(), qd[3] = wl.x(), qd[4] = wl.y(), qd[5] = wl.z();
      continue;
    }
    const Mat3 Rp = par < 0 ? Mat3::Identity() : xmat(par);
    const Vec3 op = par < 0 ? Vec3::Zero() : xpos(par);
    const Vec3 wp = par < 0 ? Vec3::Zero() : angvel(par);
    const Mat3 Roff = Rp * B[i].quat.toRotationMatrix();
    const Vec3 ooff = op + Rp * B[i].pos;
    // slides (planar roots, parent = world): displacement of the origin along each axis
    const Vec3 vo = com_linvel(i) + wb.cross(ob - xipos(i));
    for (int k = 0; k < g.nslide; ++k) {
      const DofSpec& d = dof_[g.first_dof + k];
      const Vec3 ax = Roff * d.axis;
      qpos_[g.qpos + k] = ax.dot(ob - ooff) + d.ref;
      qvel_[g.qvel + k] = ax.dot(vo);
    }
    // hinges: R_off^T R_b = R(a1,q1) R(a2,q2) R(a3,q3); decompose in the axes' basis
    const int nh = g.ndof - g.nslide;
    const DofSpec* h = &dof_[g.first_dof + g.nslide];
    Mat3 E;
    E.col(0) = h[0].axis;
    if (nh == 1) {
      E.col(1) = h[0].axis.unitOrthogonal();
    } else {
      E.col(1) = h[1].axis;
    }
    double flip = 1;
    if (nh == 3) {
      E.col(2) = h[2].axis;
      if (E.determinant() < 0) {
        E.col(2) = -h[2].axis;
        flip = -1;
      }
    } else {
      E.col(2) = E.col(0).cross(E.col(1));
    }
    const Mat3 Rj = Roff.transpose() * Rb;
    const Mat3 M = E.transpose() * Rj * E;
    Vec3 ang;
    if (nh == 1) {
      ang = Vec3(std::atan2(M(2, 1), M(1, 1)), 0, 0);
    } else {
      ang = euler_xyz(M);
      ang(2) *= flip;
    }
    for (int k = 0; k < nh; ++k) {
      const int di = g.first_dof + g.nslide + k;
      const double a = wrap_near(ang(k), prev_angle_[di]);
      prev_angle_[di] = a;
      qpos_[g.qpos + g.nslide + k] = a;
    }
    // velocities: ω_rel = Σ u_k q̇_k with the current axes u_k
    // velocities: ω_rel = Σ u_k q̇_k with the current axes u_k; the dual axes w_k (w_k·u_j =
    // δ_kj) give q̇_k = w_k·ω_rel and carry the generalised forces (kept for physics_step)
    Mat3& U = g.U;
    Mat3& Wd = g.Wd;
    Mat3 Racc = Roff;
    for (int k = 0; k < nh; ++k) {
      U.col(k) = Racc * h[k].axis;
      if (k + 1 < nh) Racc = Racc * Eigen::AngleAxisd(qpos_[g.qpos + g.nslide + k], h[k].axis).toRotationMatrix();
    }
    if (nh == 3) {
      Wd = U.inverse().transpose();
    } else {
      Wd = U;  // one axis, or two that stay orthogonal (the second turns about the first)
    }
    const Vec3 wrel = wb - wp;
    for (int k = 0; k < nh; ++k) qvel_[g.qvel + g.nslide + k] = Wd.col(k).dot(wrel);
    (void)op;
  }
}

void Model::collide() {
  // gather this step's contacts first: the effective mass of each is shared over all
  struct Found { dContactGeom g; int a, b; };
  static thread_local std::vector<Found> found;
  found.clear();
  dContactGeom cg[8];
  if (ground_) {
    const Vec3 n = to_ode(Vec3::UnitZ());
    for (size_t a = 0; a < geoms_.size(); ++a) {
      const Vec3 c = v3(dGeomGetPosition(geoms_[a].id));
      if (n.dot(c) - spec_.ground_z > geoms_[a].bound + 0.01) continue;  // bounding-sphere test
      const int k = dCollide(geoms_[a].id, ground_, 4, cg, sizeof(dContactGeom));
      for (int i = 0; i < k; ++i) found.push_back({cg[i], int(a), -1});
    }
  }
  for (const auto& [a, b] : pairs_) {
    const Vec3 ca = v3(dGeomGetPosition(geoms_[a].id)), cb = v3(dGeomGetPosition(geoms_[b].id));
    if ((ca - cb).norm() > geoms_[a].bound + geoms_[b].bound) continue;
    const int k = dCollide(geoms_[a].id, geoms_[b].id, 4, cg, sizeof(dContactGeom));
    for (int i = 0; i < k; ++i) found.push_back({cg[i], a, b});
  }
  n_feedback_ = 0;
  if (found.empty()) return;
  const double m_eff = total_mass_ / double(found.size());
  for (const Found& f : found) {
    const GeomRec& A = geoms_[f.a];
    const bool ground = f.b < 0;
    // friction and contact dimension mix by max (MuJoCo's rule for equal priorities)
    const double mu = ground ? std::max(A.friction, spec_.ground_friction) : std::max(A.friction, geoms_[f.b].friction);
    const int condim = ground ? std::max(A.condim, spec_.ground_condim) : std::max(A.condim, geoms_[f.b].condim);
    dContact c{};
    const double d = impedance(spec_.contact_solimp, f.g.depth);
    c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1 | dContactSlip1 | dContactSlip2;
    c.surface.mu = condim >= 3 ? mu : 0;
    c.surface.soft_erp = contact_erp_;
    c.surface.soft_cfm = soft_cfm(d, m_eff, contact_cfm_unit_);
    // MuJoCo's friction rows are soft too (reference acceleration −b·v, same impedance): a
    // velocity-only damper of m_eff·d/(1−d)·b, i.e. ODE's force-dependent slip
    c.surface.slip1 = c.surface.slip2 = soft_cfm(d, m_eff, contact_slip_unit_);
    c.geom = f.g;
    const dJointID j = dJointCreateContact(world_, contacts_, &c);
    dJointAttach(j, dGeomGetBody(A.id), ground ? nullptr : dGeomGetBody(geoms_[f.b].id));
    if (spec_.contact_feedback && n_feedback_ < int(feedback_.size())) {
      dJointSetFeedback(j, &feedback_[n_feedback_]);
      fb_rec_[n_feedback_] = {A.body, ground ? -1 : geoms_[f.b].body, from_ode(v3(f.g.pos))};
      ++n_feedback_;
    }
  }
}

void Model::apply_fluid() {
  const double rho = spec_.fluid_density, beta = spec_.fluid_viscosity;
  for (int b = 0; b < nbody(); ++b) {
    const Body& bd = bodies_[b];
    if (bd.mass <= 0) continue;
    const Mat3 Rpr = xmat(b) * bd.fluid_R;  // principal frame in the world
    const Vec3 vl = Rpr.transpose() * com_linvel(b), wl = Rpr.transpose() * angvel(b);
    const Vec3& r = bd.fluid_r;
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    if (rho > 0) {
      for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3, k = (i + 2) % 3;
        f(i) -= 2 * rho * r(j) * r(k) * std::abs(vl(i)) * vl(i);
        t(i) -= 0.5 * rho * r(i) * (std::pow(r(j), 4) + std::pow(r(k), 4)) * std::abs(wl(i)) * wl(i);
      }
    }
    if (beta > 0) {
      const double req = r.mean();
      f -= 6 * beta * kPi * req * vl;
      t -= 8 * beta * kPi * req * req * req * wl;
    }
    const Vec3 fw = to_ode(Rpr * f), tw = to_ode(Rpr * t), pw = to_ode(xipos(b));
    const dBodyID id = phys_[bd.phys].id;
    dBodyAddForceAtPos(id, fw.x(), fw.y(), fw.z(), pw.x(), pw.y(), pw.z());
    dBodyAddTorque(id, tw.x(), tw.y(), tw.z());
  }
}

void Model::physics_step(const double* ctrl) {
  const double h = spec_.timestep;
  const auto& B = spec_.bodies;
  // generalised forces per dof: motors and joint springs
  double Q[64];
  double* Qv = nv_ <= 64 ? Q : nullptr;
  if (!Qv) throw std::logic_error("too many dofs");
  std::fill(Qv, Qv + nv_, 0.0);
  for (size_t a = 0; a < act_.size(); ++a) Qv[act_[a].qvel] += act_[a].gear * ctrl[a];
  for (size_t k = 0; k < dof_.size(); ++k)
    if (dof_[k].stiffness != 0) Qv[dof_info_[k].qvel_index] -= dof_[k].stiffness * qpos_[dof_info_[k].qpos_index];
  for (auto& g : groups_) {
    if (g.free || g.ndof == g.nslide) continue;
    const int i = g.body, par = B[i].parent;
    const int nh = g.ndof - g.nslide;
    const DofSpec* hd = &dof_[g.first_dof + g.nslide];
    const Mat3& Wd = g.Wd;  // dual axes of the current pose (read_state)
    Vec3 T = Vec3::Zero();
    for (int k = 0; k < nh; ++k) T += Wd.col(k) * Qv[g.qvel + g.nslide + k];
    if (T.squaredNorm() > 0) {
      const Vec3 To = to_ode(T);
      dBodyAddTorque(phys_[bodies_[i].phys].id, To.x(), To.y(), To.z());
      if (par >= 0) dBodyAddTorque(phys_[bodies_[par].phys].id, -To.x(), -To.y(), -To.z());
    }
    for (int k = 0; k < nh; ++k) {
      const int di = g.first_dof + g.nslide + k;
      const double s = Wd.col(k).norm();
      const Vec3 ax = to_ode(Wd.col(k) / s);
      const double q = qpos_[g.qpos + g.nslide + k], qd = qvel_[g.qvel + g.nslide + k];
      if (g.limits) {
        dJointSetAMotorAxis(g.limits, k, 0, ax.x(), ax.y(), ax.z());
        dJointSetAMotorAngle(g.limits, k, q);
        if (hd[k].limited) {
          // impedance at the current violation of the range
          const double viol = std::max({hd[k].lo - q, q - hd[k].hi, 0.0});
          const double d = impedance(spec_.limit_solimp, viol);
          dJointSetAMotorParam(g.limits, dParamStopCFM + k * dParamGroup, soft_cfm(d, 1, limit_cfm_[di]) * s * s);
        }
      }
      if (g.drive) {
        dJointSetAMotorAxis(g.drive, k, 0, ax.x(), ax.y(), ax.z());
        const double Ia = hd[k].armature, b = hd[k].damping;
        const int off = k * dParamGroup;
        if (Ia > 0 || b > 0) {
          // implicit damper towards the armature's momentum: target Ia q̇/(Ia + b h)
          dJointSetAMotorParam(g.drive, dParamVel + off, (Ia * qd / (Ia + b * h)) / s);
          dJointSetAMotorParam(g.drive, dParamCFM + off, 1.0 / (s * s * (Ia / h + b)));
        }
      }
    }
  }
  if (spec_.fluid_density > 0 || spec_.fluid_viscosity > 0) apply_fluid();
  collide();
  dWorldStep(world_, h);
  dJointGroupEmpty(contacts_);
}

void Model::step(const double* ctrl) {
  const double lim = spec_.ctrl_limit;
  for (int a = 0; a < nu(); ++a) {
    const double c = ctrl[a];
    ctrl_[a] = c < -lim ? -lim : (c > lim ? lim : c);
  }
  for (int s = 0; s < spec_.frame_skip && finite_; ++s) {
    try {
      physics_step(ctrl_.data());
    } catch (const OdeFailure&) {
      // the world may be inconsistent after an aborted step: the owner rebuilds the model
      dJointGroupEmpty(contacts_);
      finite_ = false;
      broken_ = true;
      return;
    }
    read_state();
  }
  if (!finite_) return;
  if (spec_.contact_feedback) {
    // contact forces of the last physics step, as MuJoCo's cfrc_ext (about the com)
    std::fill(cfrc_.begin(), cfrc_.end(), 0.0);
    const Vec3 c = mass_center();
    for (int k = 0; k < n_feedback_; ++k) {
      const FbRec& r = fb_rec_[k];
      const Vec3 f1 = from_ode(v3(feedback_[k].f1));
      // ODE reports the force on each body; torques about the contact point are zero
      auto add = [&](int b, const Vec3& f) {
        double* row = cfrc_.data() + size_t(b + 1) * 6;
        const Vec3 t = (r.p - c).cross(f);
        for (int j = 0; j < 3; ++j) row[j] += t(j), row[3 + j] += f(j);
      };
      add(r.b1, f1);
      if (r.b2 >= 0) add(r.b2, from_ode(v3(feedback_[k].f2)));
    }
  }
}

void Model::cinert(double* out) const {
  std::fill(out, out + size_t(nbody() + 1) * 10, 0.0);
  const Vec3 c = mass_center();
  for (int b = 0; b < nbody(); ++b) {
    const Mat3 R = xmat(b);
    const double m = bodies_[b].mass;
    const Vec3 d = xipos(b) - c;
    const Mat3 I = R * bodies_[b].inertia_local * R.transpose() + m * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    double* o = out + size_t(b + 1) * 10;
    o[0] = I(0, 0), o[1] = I(1, 1), o[2] = I(2, 2), o[3] = I(0, 1), o[4] = I(0, 2), o[5] = I(1, 2);
    o[6] = m * d.x(), o[7] = m * d.y(), o[8] = m * d.z(), o[9] = m;
  }
}

void Model::cvel(double* out) const {
  std::fill(out, out + size_t(nbody() + 1) * 6, 0.0);
  const Vec3 c = mass_center();
  for (int b = 0; b < nbody(); ++b) {
    const Vec3 w = angvel(b), v = com_linvel(b) + w.cross(c - xipos(b));
    double* o = out + size_t(b + 1) * 6;
    for (int j = 0; j < 3; ++j) o[j] = w(j), o[3 + j] = v(j);
  }
}

void Model::cfrc_ext(double* out) const { std::copy(cfrc_.begin(), cfrc_.end(), out); }

void Model::qfrc_actuator(double* out) const {
  std::fill(out, out + nv_, 0.0);
  for (size_t a = 0; a < act_.size(); ++a) out[act_[a].qvel] += act_[a].gear * ctrl_[a];
}

}  // namespace fdpi::sim::loco
