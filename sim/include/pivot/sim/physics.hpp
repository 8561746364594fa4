// pivot's quasi-dynamic frictional contact engine. Rigid bodies (cuboids, cylinders, convex
// meshes, the robot's fingertip, a gripper's finger pads) against the static shelf and each other;
// each step the body velocities minimise a quadratic (mass over the step, plus the fingertip's
// drive) under exact circular friction cones relaxed in the convex Anitescu way, solved by block
// Gauss-Seidel with warm starts and, for larger contact sets, subspace (active-set Newton) steps
// between sweeps. The fingertip is a floating body driven by the hybrid force-velocity execution
// law; the Panda follows it by inverse kinematics and its joint torques are recorded. docs/sim.md
// describes the model, its parameters and its artefacts.
//
// Frames and units: world W (z up), each body's frame B at its centre of mass with the axes of the
// object frame O; metres, seconds, kilograms, newtons. Twists and wrenches are [linear; angular]
// in world axes, the angular part about the body's origin.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pivot/hfvc.hpp"
#include "pivot/sim/contact.hpp"
#include "pivot/sim/robot.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim {

using pivot::Matrix6d;
using pivot::Vector6d;

// What a geometry is made of; it sets the default friction of the pairs it is part of.
enum class Material : std::uint8_t { kShelfWall, kShelfBottom, kObject, kFinger };

// Default friction coefficients per pair (the published data-generation values): a pair with the
// finger uses `finger`, a pair with a shelf board uses that board's value, object-object `object`.
struct FrictionDefaults {
  double shelf_wall = 0.1;
  double shelf_bottom = 0.5;
  double object = 0.5;
  double finger = 1.0;
};

struct PhysicsOptions {
  double control_dt = 0.01;  // s, one step()
  int substeps = 5;          // solver steps per control step: h = control_dt / substeps
  // Carry momentum from one solver step to the next (dynamic mode). Off: quasi-dynamic, each
  // step's velocity comes from this step's forces only.
  bool inertia = false;
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // m/s^2; the fingertip is gravity-compensated
  double contact_margin = 0.002;             // m: points with a larger gap are not contacts
  double stabilisation = 0.2;                // share of a penetration removed per solver step
  // Normal compliance, (m/s)/N: makes statically indeterminate contact sets (a box on four
  // floor points pressed against four wall points) converge quickly; tangential stays rigid so
  // sticking does not creep.
  double normal_compliance = 1e-4;
  int max_iterations = 300;  // Gauss-Seidel sweeps per solver step
  double tolerance = 1e-6;   // m/s: stop when no sweep changes a velocity more
  FrictionDefaults friction;
  int cylinder_segments = 32;  // sides of the prism that stands for a cylinder
  bool arm_follows = true;     // IK of the arm to the fingertip after every control step
};

// The options' own bounds: a positive control_dt, 1..1000 substeps, finite gravity, non-negative
// margin, compliance and friction, stabilisation in [0, 1], at least one iteration, a positive
// tolerance, at least 3 cylinder segments. step() refuses a model whose options fail it.
[[nodiscard]] Status check_physics_options(const PhysicsOptions& options);

// Bodies' masses (kg) the solver is built for: lighter ones make every step's system singular,
// heavier ones sink through the compliant floor.
inline constexpr double kMinBodyMass = 1e-6, kMaxBodyMass = 1e4;

// Gains of the execution law w = Sv·e_v + Sf·f_e − D·v (appendix B.3, Table 4, simulation row).
struct DriveGains {
  Vector6d Sv = Vector6d::Constant(300.0);  // N/m, N·m/rad
  Vector6d Sf = Vector6d::Constant(1.0);
  Vector6d D = (Vector6d() << 10, 10, 10, 1, 1, 1).finished();  // N·s/m, N·m·s/rad
  // The reference may lead the hand by at most this much (m, rad), as a torque-controlled arm
  // limits its pose error; it bounds the force a blocked velocity direction builds up.
  double max_position_error = 0.05;
  double max_rotation_error = 0.5;
};

// The robot's fingertip: a sphere, or a box (a small patch), as a floating body.
struct FingertipSpec {
  ShapeType shape = ShapeType::kSphere;
  double radius = 0.005;                                       // sphere, m
  Eigen::Vector3d box_size = Eigen::Vector3d::Constant(0.01);  // box patch, m
  double mass = 0.1;                                           // kg
  double rotational_inertia = 1e-3;                            // kg m^2, about each axis
  DriveGains gains;
};

// A gripper finger pad: a floating box, gravity-compensated like the fingertip, driven towards a
// reference pose by an impedance law along the reference's own axes (linear then angular):
// w_i = clamp(stiffness_i · e_i, ±force_limit_i) − damping_i · v_i, with e the pose error of the
// reference from the pad and the unclamped part implicit in the step (stable at any step). An axis
// whose stiffness term passes its limit pushes with the limit: a gripper closing onto an object
// with a force limit, as the Franka Hand's grasp does. Two pads make the hand's two fingers; they
// touch the objects, the shelf and each other through the same contacts as every other body. By
// convention the pad's y axis is the closing axis. Damping over stiffness is the same 1/75 s on
// every axis, so that the pads lag their moving references alike and a held object follows the
// hand's rotation without internal twist.
struct PadSpec {
  Eigen::Vector3d box_size{0.02, 0.008, 0.018};  // m, in the pad's frame
  double mass = 0.05;                            // kg
  double rotational_inertia = 1e-4;              // kg m^2, about each axis
  Vector6d stiffness = (Vector6d() << 3000, 3000, 3000, 30, 30, 30).finished();  // N/m, N·m/rad
  Vector6d damping = (Vector6d() << 40, 40, 40, 0.4, 0.4, 0.4).finished();  // N·s/m, N·m·s/rad
};

// The hand's command (core's type): see pivot/hfvc.hpp.
using HfvcCommand = pivot::HfvcCommand;

// One geometry: a shape fixed to a body (body >= 0) or to the world (body == -1).
struct Geometry {
  std::string name;
  Shape shape;
  int body = -1;
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  // in its body, or X_WG when static
  Material material = Material::kObject;
  Label label = Label::kObject;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box sizes / (d, d, h) for drawing; 0: mesh
};

struct RigidBody {
  std::string name;
  double mass = 0.0;                                    // kg
  Eigen::Matrix3d inertia_B = Eigen::Matrix3d::Zero();  // about the centre of mass, in B
  int geometry = -1;
  bool driven = false;  // the fingertip or a pad
  int pad = -1;         // index into PhysicsModel::pads(), -1 if not a pad
  Eigen::Isometry3d X_WB_initial = Eigen::Isometry3d::Identity();
};

// The immutable description of a world. Build it with the add_* calls (or from a Scene), then
// make a PhysicsData from it. Copyable and movable.
class PhysicsModel {
 public:
  explicit PhysicsModel(PhysicsOptions options = {});
  PhysicsModel(const PhysicsModel&) = default;
  PhysicsModel& operator=(const PhysicsModel&) = default;
  PhysicsModel(PhysicsModel&&) = default;
  PhysicsModel& operator=(PhysicsModel&&) = default;

  // A static box of full side lengths `size` at X_WG. Returns its geometry index through `index`.
  Status add_static_box(const std::string& name, const Eigen::Isometry3d& X_WG,
                        const Eigen::Vector3d& size, Material material, int* index = nullptr);
  // A dynamic object whose frame O is at X_WO: a box, a cylinder about O z, or a convex mesh
  // in O; mass in kg, inertia from the shape at uniform density. Errors: non-positive or
  // non-finite mass or size, a mesh that is not a convex solid.
  Status add_box(const std::string& name, const Eigen::Vector3d& size, double mass,
                 const Eigen::Isometry3d& X_WO, int* body = nullptr);
  Status add_cylinder(const std::string& name, double radius, double height, double mass,
                      const Eigen::Isometry3d& X_WO, int* body = nullptr);
  Status add_mesh(const std::string& name, const TriangleMesh& mesh, double mass,
                  const Eigen::Isometry3d& X_WO, int* body = nullptr);
  // The fingertip, starting at X_WF (its frame's orientation is the robot tip's).
  Status add_fingertip(const FingertipSpec& spec, const Eigen::Isometry3d& X_WF);
  // A gripper pad starting at X_WP (its reference starts there too). Errors: bad sizes, mass or
  // gains (finite, non-negative).
  Status add_pad(const std::string& name, const PadSpec& spec, const Eigen::Isometry3d& X_WP,
                 int* body = nullptr);
  // The arm that follows the fingertip (its tip link must be the fingertip's frame).
  void set_arm(std::shared_ptr<const RobotModel> arm, const Eigen::Isometry3d& X_WBase,
               const Eigen::VectorXd& q_seed);
  // Overrides the friction of one pair of geometries (in either order).
  Status set_pair_friction(int geometry_a, int geometry_b, double mu);

  [[nodiscard]] double friction(int geometry_a, int geometry_b) const;
  [[nodiscard]] const PhysicsOptions& options() const { return options_; }
  [[nodiscard]] const std::vector<Geometry>& geometries() const { return geometries_; }
  [[nodiscard]] const std::vector<RigidBody>& bodies() const { return bodies_; }
  [[nodiscard]] int fingertip() const { return fingertip_; }  // body index, -1 if none
  [[nodiscard]] const FingertipSpec& fingertip_spec() const { return fingertip_spec_; }
  [[nodiscard]] const std::vector<int>& pads() const { return pads_; }  // body indices
  [[nodiscard]] const std::vector<PadSpec>& pad_specs() const { return pad_specs_; }
  [[nodiscard]] const RobotModel* arm() const { return arm_.get(); }
  [[nodiscard]] const Eigen::Isometry3d& arm_base() const { return X_WBase_; }
  [[nodiscard]] const Eigen::VectorXd& arm_seed() const { return q_seed_; }

 private:
  Status add_body(const std::string& name, Shape shape, const Eigen::Vector3d& size, double mass,
                  const Eigen::Matrix3d& inertia_B, const Eigen::Vector3d& com_O,
                  const Eigen::Isometry3d& X_WO, int* body);

  PhysicsOptions options_;
  std::vector<Geometry> geometries_;
  std::vector<RigidBody> bodies_;
  struct PairFriction {
    int a, b;
    double mu;
  };
  std::vector<PairFriction> pair_friction_;
  int fingertip_ = -1;
  FingertipSpec fingertip_spec_;
  std::vector<int> pads_;
  std::vector<PadSpec> pad_specs_;
  std::shared_ptr<const RobotModel> arm_;
  Eigen::Isometry3d X_WBase_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_seed_;
};

// The world of a scene: its shelf boards, its objects (catalogue masses), and optionally the
// fingertip at X_WF with the scene's robot following it.
Status build_physics_model(const Scene& scene, const PhysicsOptions& options,
                           const FingertipSpec* fingertip, const Eigen::Isometry3d& X_WF,
                           PhysicsModel& out);

// A solved contact of the last solver step.
struct Contact {
  int geometry_a = -1, geometry_b = -1;  // B is pushed along +n_W
  int body_a = -1, body_b = -1;          // -1: the world
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d t1_W = Eigen::Vector3d::UnitX(), t2_W = Eigen::Vector3d::UnitY();
  double gap = 0.0;  // m, negative: penetration
  double mu = 0.0;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // N on B in (n, t1, t2); A gets the opposite
  std::uint32_t feature = 0;

  [[nodiscard]] Eigen::Vector3d force_W() const {
    return n_W * force.x() + t1_W * force.y() + t2_W * force.z();
  }
};

// Counters of numerical trouble, never silently dropped.
struct PhysicsDiagnostics {
  std::uint64_t solver_steps = 0;
  std::uint64_t unconverged_steps = 0;  // hit max_iterations
  std::uint64_t subspace_steps = 0;     // active-set steps taken between sweeps
  std::uint64_t ik_failures = 0;        // arm could not reach the fingertip
  int last_iterations = 0;
  double max_penetration = 0.0;  // m, over the run
};

// The mutable state of a world. Copyable and movable; copying gives an independent world.
struct PhysicsData {
  PhysicsData() = default;
  explicit PhysicsData(const PhysicsModel& model);

  double time = 0.0;
  std::uint64_t step_count = 0;
  std::vector<Eigen::Isometry3d> X_WB;      // per body
  std::vector<Vector6d> V_WB;               // per body, [v of the centre of mass; omega]
  std::vector<Vector6d> external_wrench_W;  // per body, applied at the centre of mass; user-set
  std::vector<Contact> contacts;

  // The fingertip's controller.
  HfvcCommand command;
  Eigen::Isometry3d X_WRef = Eigen::Isometry3d::Identity();  // the reference pose it tracks
  Vector6d applied_wrench_W = Vector6d::Zero();  // the execution law's wrench, last solver step
  Vector6d external_wrench_fingertip_W = Vector6d::Zero();  // contact wrench on the fingertip
  // The pads' drives, indexed like PhysicsModel::pads(): set X_WRef and force_limit between steps.
  struct PadDrive {
    Eigen::Isometry3d X_WRef = Eigen::Isometry3d::Identity();  // its axes are the drive's axes
    Vector6d force_limit = Vector6d::Constant(1e30);           // N, N·m, per axis of X_WRef
    Vector6d contact_wrench_W = Vector6d::Zero();  // sum of the pad's contact wrenches, last step
  };
  std::vector<PadDrive> pads;
  // The arm.
  Eigen::VectorXd q, tau;  // joint positions (rad) and torques τ = Jᵀw (N·m)
  RobotData robot;
  bool arm_tracking = false;  // the last IK converged

  PhysicsDiagnostics diagnostics;

  // Pose of a body's object frame O (the frame of its scene object).
  [[nodiscard]] Eigen::Isometry3d X_WO(const PhysicsModel& model, int body) const;

  // Solver workspace (kept between steps for warm starts and to avoid allocation).
  struct Row {
    int slot_a = -1, slot_b = -1;
    Eigen::Matrix<double, 6, 3> Ma, Mb;  // H^-1 Jᵀ for each side
    Eigen::Matrix<double, 3, 6> Ja, Jb;
    Eigen::Matrix3d W, W_inv;
    Eigen::Vector3d bias;
  };
  std::vector<Row> rows;
  std::vector<Contact> previous;
  std::vector<ContactPoint> points;
  std::vector<Matrix6d> H_inv;
  std::vector<Vector6d> v, v_sweep;
  // The state at the start of a step, put back when a substep fails.
  struct Saved {
    double time = 0.0;
    std::vector<Eigen::Isometry3d> X_WB;
    std::vector<Vector6d> V_WB;
    std::vector<Contact> contacts;
    Eigen::Isometry3d X_WRef = Eigen::Isometry3d::Identity();
    Vector6d applied = Vector6d::Zero(), external = Vector6d::Zero();
    PhysicsDiagnostics diagnostics;
    std::vector<PadDrive> pads;
  } saved;
  // The subspace step's workspace: per contact its basis (columns of P) and first variable, the
  // reduced matrix, right-hand side and step (grown, never shrunk).
  struct Subspace {
    std::vector<Eigen::Matrix3d> P;
    std::vector<int> size, offset;
    std::vector<Eigen::Vector3d> u, step, projected, best;
    std::vector<double> K0, K, r0, r;
    std::vector<Vector6d> dv;
  } subspace;
};

// Sets the fingertip's command. The reference keeps its lead along directions that stay
// velocity-controlled and is reset to the fingertip's pose along the others. Errors (nothing
// changes): no fingertip, n_velocity outside 0..6, non-finite entries, rows of T not orthonormal.
Status set_command(const PhysicsModel& model, PhysicsData& data, const HfvcCommand& command);

// Advances by one control step (options.substeps solver steps), then moves the arm. Errors
// (nothing changes, whichever substep failed): data not made for this model, a non-finite or
// improper pose, a non-finite velocity or one past 1e4 m/s (rad/s), a non-finite external wrench,
// or a state the solver left non-finite or past that speed.
Status step(const PhysicsModel& model, PhysicsData& data);
// One solver step of h seconds.
Status solver_step(const PhysicsModel& model, PhysicsData& data, double h);

// Kinetic energy plus gravitational potential energy of the undriven bodies (J), for tests.
[[nodiscard]] double mechanical_energy(const PhysicsModel& model, const PhysicsData& data);

}  // namespace pivot::sim
