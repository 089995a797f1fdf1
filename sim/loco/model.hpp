// An articulated robot on ODE, described the way MuJoCo describes it.
//
// A ModelSpec is a tree of bodies in MuJoCo's terms: each body has a frame (position and
// orientation relative to its parent's frame), geoms (capsules, spheres) whose volume times
// density gives its mass and inertia (MuJoCo's inertiafromgeom rule), and the joints that
// connect it to its parent: a chain of hinges about one anchor, a planar root (slides then
// one hinge), a free joint, or none (welded, merged into the parent's ODE body).
//
// Model builds that tree in ODE (maximal coordinates) and keeps MuJoCo's generalised view:
// qpos / qvel in MuJoCo's order, forward kinematics to set a state, the inverse to read one,
// generalised forces (motor gear × ctrl, joint springs) applied as torque couples, joint
// armature and damping emulated by an implicit per-dof motor row (see model.cpp), soft joint
// limits and soft contacts from the solref/solimp time constants, MuJoCo's inertia-box fluid
// model, and the com-based quantities the Humanoid observation needs (cinert, cvel,
// cfrc_ext). ODE's deterministic stepper (dWorldStep) is used: dWorldQuickStep shuffles its
// rows with ODE's process-wide random seed, so results would depend on the thread count.
#pragma once
#include <ode/ode.h>

#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace fdpi::sim::loco {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

struct GeomSpec {
  enum Type { Capsule, Sphere } type = Capsule;
  std::string name;
  Vec3 a{0, 0, 0};        // capsule segment start (sphere: centre), body frame
  Vec3 b{0, 0, 0};        // capsule segment end, body frame
  double radius = 0;      // m
  double friction = 1.0;  // sliding friction (MuJoCo friction[0])
  int condim = 3;         // 1 = frictionless, 3 = sliding friction
  double density = -1;    // kg/m³ (< 0: the model's default)
};

struct DofSpec {
  enum Type { Hinge, Slide } type = Hinge;
  std::string name;
  Vec3 axis{0, 0, 1};    // body frame (normalised when built)
  Vec3 anchor{0, 0, 0};  // body frame (hinges)
  bool limited = false;
  double lo = 0, hi = 0;  // range: rad (hinge), m (slide)
  double stiffness = 0;   // spring towards q = 0 (N·m/rad)
  double damping = 0;     // viscous (N·m·s/rad)
  double armature = 0;    // rotor inertia added to the dof (kg·m²)
  double ref = 0;         // qpos of the reference pose (Hopper's rootz: 1.25)
};

struct BodySpec {
  std::string name;
  int parent = -1;                   // index into bodies (-1 = world); parents come first
  Vec3 pos{0, 0, 0};                 // frame origin in the parent frame
  Quat quat = Quat::Identity();      // frame orientation in the parent frame
  bool free = false;                 // free joint: qpos (x, y, z, qw, qx, qy, qz), qvel (v, ω local)
  std::vector<DofSpec> dofs;         // joints to the parent, in MuJoCo's order
  std::vector<GeomSpec> geoms;
};

struct ActuatorSpec {
  std::string dof;  // joint name
  double gear = 1;  // torque = gear × clip(ctrl)
};

// Planar robots: XZ = slide x, slide z, hinge y (HalfCheetah, Hopper, Walker2d); XY = the
// Swimmer's plane. ODE constrains the root body with its Plane2D joint (z = 0 plane), so XZ
// models are simulated in a frame rotated by +90° about x (MuJoCo z → ODE y).
enum class Plane { None, XZ, XY };

struct ModelSpec {
  std::string name;
  std::vector<BodySpec> bodies;
  std::vector<ActuatorSpec> actuators;
  double density = 1000;     // default geom density (kg/m³)
  double total_mass = 0;     // MuJoCo settotalmass (0 = off)
  double timestep = 0.01;    // physics step (s)
  int frame_skip = 1;        // physics steps per control step
  double ctrl_limit = 1.0;   // ctrlrange ±
  Vec3 gravity{0, 0, -9.81};
  Plane plane = Plane::None;
  bool ground = true;              // a floor plane at z = ground_z
  double ground_z = 0;
  double ground_friction = 1.0;
  int ground_condim = 3;
  bool self_collision = false;     // geoms of bodies that are not parent and child collide
  // softness: MuJoCo solref (time constant, damping ratio) and solimp (d0, dmax, width,
  // midpoint, power) for contacts and joint limits (MuJoCo defaults)
  struct SolImp { double d0 = 0.9, dmax = 0.95, width = 0.001, mid = 0.5, power = 2; };
  double contact_timeconst = 0.02, limit_timeconst = 0.02;
  SolImp contact_solimp, limit_solimp;
  // MuJoCo's inertia-box fluid model (Swimmer): medium density and viscosity
  double fluid_density = 0, fluid_viscosity = 0;
  bool contact_feedback = false;   // record contact forces per body (cfrc_ext)
};

// A robot in an ODE world. Not copyable; one per env.
class Model {
 public:
  explicit Model(const ModelSpec& spec);
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelSpec& spec() const { return spec_; }
  int nq() const { return nq_; }      // generalised positions
  int nv() const { return nv_; }      // generalised velocities
  int nu() const { return int(act_.size()); }
  int nbody() const { return int(bodies_.size()); }  // MuJoCo bodies (world excluded)
  double dt() const { return spec_.timestep * spec_.frame_skip; }

  // the reference pose (MuJoCo qpos0) and per-dof lookups
  const std::vector<double>& qpos0() const { return qpos0_; }
  int dof_qpos(const std::string& name) const;   // qpos index of a joint (throws if unknown)
  int body_index(const std::string& name) const;  // body index (throws if unknown)

  // place the robot at (qpos, qvel) by forward kinematics (velocities included)
  void set_state(const double* qpos, const double* qvel);
  // frame_skip physics steps with ctrl (nu, clipped to ±ctrl_limit); then re-reads the state
  void step(const double* ctrl);
  // the generalised state read from ODE after the last set_state / step
  const double* qpos() const { return qpos_.data(); }  // (nq)
  const double* qvel() const { return qvel_.data(); }  // (nv)
  // false once any body's position or velocity is NaN / inf
  bool finite() const { return finite_; }
  // true after ODE aborted a step (a blow-up): the model must be rebuilt before reuse
  bool broken() const { return broken_; }

  // kinematics of MuJoCo body b (world coordinates, MuJoCo frame)
  Vec3 xpos(int b) const;    // frame origin
  Mat3 xmat(int b) const;    // frame orientation
  Vec3 xipos(int b) const;   // centre of mass
  Vec3 com_linvel(int b) const;  // linear velocity of the centre of mass
  Vec3 angvel(int b) const;      // angular velocity
  double body_mass(int b) const { return bodies_[b].mass; }
  double total_mass() const { return total_mass_; }
  Vec3 mass_center() const;      // Σ m·xipos / Σ m (Gymnasium's mass_center)

  // MuJoCo's com-based quantities, rows per body with the world body first (all zeros):
  // cinert (nbody+1) × 10 = (Ixx, Iyy, Izz, Ixy, Ixz, Iyz, m·cx, m·cy, m·cz, m) about the
  // whole-body centre of mass in world axes; cvel (nbody+1) × 6 = (ω, v of the point at the
  // centre of mass moving with the body); cfrc_ext (nbody+1) × 6 = (torque about the centre
  // of mass, force) of the contact forces on the body in the last physics step;
  // qfrc_actuator (nv) = gear × ctrl on the actuated dofs.
  void cinert(double* out) const;
  void cvel(double* out) const;
  void cfrc_ext(double* out) const;
  void qfrc_actuator(double* out) const;

  // hinge dofs: the physical angle range check used by tests (q of every limited dof)
  struct DofInfo {
    std::string name;
    DofSpec::Type type;
    int qpos_index, qvel_index;
    bool limited;
    double lo, hi;
  };
  const std::vector<DofInfo>& dofs() const { return dof_info_; }

 private:
  struct Body;
  struct Group;
  void build();
  void forward_frames(const double* qpos, std::vector<Mat3>& R, std::vector<Vec3>& o) const;
  void read_state();
  void refresh_cache();
  void physics_step(const double* ctrl);
  void collide();
  void apply_fluid();
  Vec3 to_ode(const Vec3& v) const { return W_ * v; }
  Vec3 from_ode(const Vec3& v) const { return W_.transpose() * v; }

  ModelSpec spec_;
  Mat3 W_ = Mat3::Identity();  // MuJoCo world → ODE world rotation
  int nq_ = 0, nv_ = 0;
  double total_mass_ = 0;

  struct Body {              // one MuJoCo body
    int parent = -1;         // MuJoCo parent (-1 world)
    int phys = -1;           // index of the ODE body carrying it
    Mat3 rel_R;              // this frame in the ODE body's frame
    Vec3 rel_p;
    double mass = 0;
    Vec3 com_local;          // centre of mass in this body's frame
    Mat3 inertia_local;      // inertia about the com, this body's frame
    int group = -1;          // joint group connecting it to its parent (-1 welded)
    Vec3 fluid_r;            // inertia-box half sizes (principal frame)
    Mat3 fluid_R;            // principal frame in the body frame
  };
  struct Phys {              // one ODE body
    dBodyID id = nullptr;
    int owner = -1;          // the MuJoCo body whose frame it carries
    Vec3 com_local;          // its centre of mass in the owner frame
    double mass = 0;
    Mat3 R;                  // cached state (MuJoCo frame): orientation, centre of mass,
    Vec3 c, v, w, o;         // its velocity, angular velocity, owner frame origin
  };
  struct Group {             // the joints between one body and its parent
    int body = -1;
    int first_dof = 0, ndof = 0, nslide = 0;
    int qpos = 0, qvel = 0;  // first indices
    bool free = false;
    dJointID joint = nullptr;   // hinge / universal / ball / plane2d / none (free)
    dJointID limits = nullptr;  // AMotor (user mode) carrying limit rows (2–3 hinges)
    dJointID drive = nullptr;   // AMotor (user mode) carrying the armature + damping rows
    Vec3 anchor;                // hinge anchor, body frame
    Mat3 U = Mat3::Zero();      // current world hinge axes (columns, nh used)
    Mat3 Wd = Mat3::Zero();     // their dual axes (w_k·u_j = δ_kj)
  };
  std::vector<Body> bodies_;
  std::vector<Phys> phys_;
  std::vector<Group> groups_;
  std::vector<DofSpec> dof_;          // every non-free dof, group order
  std::vector<int> dof_group_;
  std::vector<DofInfo> dof_info_;
  std::vector<double> limit_cfm_;     // per dof: 1/(I_eff (hk + b)), I_eff from the subtree
  std::vector<double> qpos0_;
  std::vector<double> qpos_, qvel_;
  std::vector<double> prev_angle_;    // per dof: last hinge angle (continuous unwrapping)
  struct Act { int dof; int qvel; double gear; };
  std::vector<Act> act_;
  std::vector<double> ctrl_;          // clipped ctrl of the last step
  // ODE objects
  dWorldID world_ = nullptr;
  dThreadingImplementationID threading_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  dGeomID ground_ = nullptr;
  struct GeomRec { dGeomID id; int body; double friction; int condim; double bound; };
  std::vector<GeomRec> geoms_;
  std::vector<std::pair<int, int>> pairs_;  // self-collision geom pairs
  double contact_erp_ = 0.2;     // ERP = hk/(hk + b) of solref
  double contact_cfm_unit_ = 0;  // 1/(hk + b): CFM = (1 − d)/(d · m_eff) × this
  double contact_slip_unit_ = 0; // 1/b: friction-row CFM = (1 − d)/(d · m_eff) × this
  std::vector<dJointFeedback> feedback_;
  struct FbRec { int b1, b2; Vec3 p; };     // MuJoCo bodies (-1 ground) and contact point
  std::vector<FbRec> fb_rec_;
  int n_feedback_ = 0;
  std::vector<double> cfrc_;                // (nbody+1) × 6, filled after each step
  bool finite_ = true;
  bool broken_ = false;
};

// An ODE failure inside a step (reported by ODE's error handlers).
struct OdeFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Create the thread's ODE data once (ODE requires it before collision calls in a thread).
void ensure_ode_thread();

}  // namespace fdpi::sim::loco
