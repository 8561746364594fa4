// The shelf front end of HFVC synthesis (paper appendix B.2): from the object's current and
// subgoal poses, its contacts with the environment (fixed in the world, each sticking, sliding or
// separating for the whole skill) and the hand's sticking point contact, one hybrid command per
// control step in the hand's 6-D space, with maximum velocity control (5 velocity directions and
// 1 force direction, or 6 velocity directions when the contact normal is parallel to the hand's
// velocity):
//  1. the hand twist from the velocity QP of equation (1), scaled to a speed limit;
//  2. the force direction closest to the contact normal and orthogonal to the hand's velocity
//     (a pure force: the normal minus its part along the hand's linear velocity);
//  3. the force magnitude from the QP of equation (2): friction cones (pyramids), quasi-dynamic
//     balance of the object with its acceleration in a cone around its commanded velocity, and the
//     hand's force balance.
// Step 3 always runs through Ipopt; step 1, an equality-constrained least-squares problem, is
// solved through Ipopt too when HfvcOptions::velocity_step_by_ipopt, otherwise by its KKT system
// directly (the same solution; a test checks the two agree).
//
// Frames and units: world W (z up); twists [linear; angular] in W, the hand's about its contact
// point, the object's about its centre (the origin of O); metres, radians, seconds, newtons.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pivot/hfvc.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"

namespace pivot {

enum class ContactMode : std::uint8_t { kSticking, kSliding, kSeparating };
[[nodiscard]] const char* contact_mode_name(ContactMode mode);

// An object-environment contact. A sticking contact stays where it is in the world (the object
// turns about it); a sliding one is a point of the object sliding over its plane, so it moves
// with the object within the plane; a separating one takes no part.
struct EnvironmentContact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();   // on the plane, where it was found
  Eigen::Vector3d p_O = Eigen::Vector3d::Zero();   // the object's point there
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  // the environment's normal, into free space
  double mu = 0.5;
  int plane = -1;  // into the planes it was found against
  ContactMode mode = ContactMode::kSticking;
  Eigen::Vector3d slide_W = Eigen::Vector3d::Zero();  // sliding: unit tangent, current → subgoal
};

// The primitive's support points in O: a cuboid's 8 corners, 8 points on each rim of a cylinder
// (from O x, 45° apart).
[[nodiscard]] std::vector<Eigen::Vector3d> primitive_support_points(const ObjectPrimitive& object);

// The points in O of the primitive at X_WO that can touch a plane of normal n_W (unit): a
// cuboid's 8 corners; for a cylinder 8 points on each rim, 45° apart, starting from the rim's
// point nearest the plane. When the rim is tilted to the plane (its height varies by more than
// flat_tolerance, m) that is the exact support point of the tilted cylinder (the centre −
// (h/2)·sign(n·a)·a − r·(n's part across the axis a, normalised)); when it lies flat, the point
// nearest the plane at the subgoal X_WG (the point a topple pivots about), so that the flat rim is
// spread evenly from there.
[[nodiscard]] std::vector<Eigen::Vector3d> plane_support_points(const ObjectPrimitive& object,
                                                                const Eigen::Isometry3d& X_WO,
                                                                const Eigen::Isometry3d& X_WG,
                                                                const Eigen::Vector3d& n_W,
                                                                double flat_tolerance);

struct ContactModeOptions {
  double contact_distance = 0.004;     // m: a support point this close to a plane touches it
  double separation_distance = 0.004;  // m: at the subgoal farther from its plane: separating
  double sliding_distance = 0.003;     // m: moved farther along its plane: sliding
  double wall_friction = 0.1;          // published defaults: walls, floor (FACTS.md)
  double floor_friction = 0.5;
  // Cylinders touch at plane_support_points (the exact support point); false: at the 8 fixed
  // rim points of primitive_support_points, between which a tipping cylinder's support falls.
  bool exact_cylinder_support = true;
};

// Where the contact is when the object is at X_WO (see EnvironmentContact).
[[nodiscard]] Eigen::Vector3d contact_position(const EnvironmentContact& contact,
                                               const Eigen::Isometry3d& X_WO);

// The object's contacts with the planes at X_WO (plane_support_points within contact_distance of
// a plane, inside its patch), plane by plane, each with its mode for the motion to X_WG
// (comparing the point's place at both poses).
// Errors: non-finite poses, no planes.
[[nodiscard]] logs::Status find_environment_contacts(const ObjectPrimitive& object,
                                                     const Eigen::Isometry3d& X_WO,
                                                     const Eigen::Isometry3d& X_WG,
                                                     std::span<const EnvironmentPlane> planes,
                                                     const ContactModeOptions& options,
                                                     std::vector<EnvironmentContact>& out);

// How the hand's six directions are split between velocity and force control.
enum class HfvcSplit : std::uint8_t {
  // Appendix B.2's maximum velocity control: 5 velocity directions and 1 force direction (the
  // contact normal made orthogonal to the hand's velocity), or 6 velocity directions when the
  // normal is within ~6° of the motion (a push).
  kMaximal,
  // Hou & Mason's split: velocity control along the hand twists of the object's free motions
  // under its environment contacts (n_av of them), force control in the rest.
  kMinimal,
};
[[nodiscard]] const char* hfvc_split_name(HfvcSplit split);

struct HfvcOptions {
  double max_hand_speed = 0.05;         // m/s, linear speed of the hand's contact point
  double max_hand_angular_speed = 0.5;  // rad/s
  double slow_distance = 0.01;          // m: within this position error the speed ramps down
  double slow_angle = 0.1;              // rad: likewise for rotation
  double hand_regularisation = 1e-4;    // weight of ‖v_h‖² in step 1 (makes it unique)
  // Step 1 keeps the constraint rows' directions whose singular value is at least this share of
  // the largest: near-coincident rows (a floor corner and a wall corner a millimetre apart) are
  // one constraint, not two that the twist must bend to satisfy to the last digit.
  double rank_tolerance = 1e-2;
  double parallel_tolerance = 0.1;    // |n − (n·v̂)v̂| below this (v̂: the hand's linear
                                      // velocity direction): pure velocity control
  double desired_normal_force = 1.0;  // N, on each non-separating environment contact
  double hand_friction = 1.0;         // the fingers' (FACTS.md)
  // The force QP keeps the hand's force this share inside its friction cone (it plans with
  // hand_friction · (1 − margin)), so that the patch does not sit on the edge of slipping.
  double hand_friction_margin = 0.0;
  // The floor of the hand's total normal force: the larger of min_hand_normal_force and this
  // share of the object's weight (a light object cannot take more without accelerating away).
  double min_hand_normal_force = 0.2;  // N
  double hand_normal_force_per_weight = 0.0;
  int pyramid_sides = 8;           // friction pyramid, inscribed in the cone
  double acceleration_cone = 0.2;  // rad, half-angle of the cone around v_o
  double max_acceleration = 2.0;   // m/s² (rad/s² over the object's size) per generator
  double gravity = 9.81;           // m/s², along −z_W
  bool velocity_step_by_ipopt = false;
  IpoptLinearSolver linear_solver = IpoptLinearSolver::kDense;
};

// What one synthesis step decided, for logs and tests.
struct HfvcStepReport {
  Vector6d V_WO_desired = Vector6d::Zero();  // from the pose error (unit time)
  Vector6d V_WO = Vector6d::Zero();          // the object twist the constraints allow, scaled
  Vector6d V_WH = Vector6d::Zero();          // the hand twist, scaled
  double scale = 0.0;                        // applied to step 1's answer
  int n_force = 0;                           // force-controlled directions, 0..6
  // The commanded wrench's direction and magnitude: the one force direction of the maximal
  // split (with a signed magnitude), or the unit wrench T_fᵀη_f / |T_fᵀη_f| and its norm.
  Vector6d force_direction = Vector6d::Zero();
  double force_magnitude = 0.0;  // N
  // The hand's wrench on the object from the force QP, about the hand's contact point (W).
  Vector6d hand_wrench = Vector6d::Zero();
  Eigen::VectorXd lambda;  // contact forces (W): non-separating contacts, then the hand's point(s)
  double position_error = 0.0, rotation_error = 0.0;  // to the subgoal, m and rad
  int iterations = 0;                                 // Ipopt's, over the step's QPs
  // The force QP found no contact forces that balance the object under the fixed contact mode,
  // and the command carries the least-violating force (synthesize() then returns an error).
  bool force_infeasible = false;
  // The force QP's balance residual: the largest slack of its three force rows over the object's
  // weight, and of its three torque rows over the weight times the object's half diagonal (so 0.05
  // is 5 % of the weight left unbalanced, or its torque at the half diagonal); 0 when no force QP
  // ran (velocity control only).
  double balance_residual = 0.0;
  std::string solver_status;
  double kkt_stationarity = 0.0, max_violation = 0.0;  // of the force QP's answer
};

namespace internal {
class IpoptQp;
struct ForceQpWorkspace;
}  // namespace internal

// One skill's fixed data: the object (mass kg; inertia from its primitive at uniform density),
// its environment contacts with their modes (or the planes to find them in at every step), the
// hand's contact point p_OH and the contact normal n_OH pointing into the object (unit), both in O,
// the subgoal X_WG, and the hand's contact: a sticking point (hand_patch_half_size 0) or a sticking
// square patch of that half side (m) in the contact's tangent plane, which also transmits torque
// (four point contacts at its corners).
struct HfvcTask {
  ObjectPrimitive object;
  double mass = 0.0;
  std::vector<EnvironmentContact> contacts;
  // The environment's planes. When given, the contacts are found again at every step from the
  // pose estimate (find_environment_contacts with `modes`), so that a contact that has separated
  // no longer holds the object back and one that has formed takes part; `contacts` is not used.
  std::vector<EnvironmentPlane> planes;
  ContactModeOptions modes;
  HfvcSplit split = HfvcSplit::kMaximal;
  // When non-negative, replaces HfvcOptions::hand_normal_force_per_weight for this skill.
  double hand_normal_force_per_weight = -1.0;
  Eigen::Vector3d p_OH = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_OH = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  double hand_patch_half_size = 0.0;
};

// One skill's synthesis: set the task once, then call synthesize() every control step.
// Moves; does not copy; not for two threads at once. Synthesizers in different threads run in
// parallel with the default dense linear solver; with MUMPS their Ipopt solves take turns
// (Debian's MUMPS is the sequential, non-thread-safe build).
class HfvcSynthesizer {
 public:
  explicit HfvcSynthesizer(HfvcOptions options = {});
  ~HfvcSynthesizer();
  HfvcSynthesizer(const HfvcSynthesizer&) = delete;
  HfvcSynthesizer& operator=(const HfvcSynthesizer&) = delete;
  HfvcSynthesizer(HfvcSynthesizer&&) noexcept;
  HfvcSynthesizer& operator=(HfvcSynthesizer&&) noexcept;

  // The task. Errors: non-positive mass or dimensions, non-finite inputs, a non-unit normal, a
  // negative patch size.
  [[nodiscard]] logs::Status set_task(const HfvcTask& task);

  // One control step at the estimated object pose X_WO. Errors: no task, a non-finite pose, a
  // velocity step that cannot be solved (the command then holds the hand still), a force QP with
  // no force that balances the object (report.force_infeasible, report.solver_status starts with
  // "infeasible:"; the command carries the least-violating force), or one Ipopt did not solve
  // (the command is pure velocity control). The force magnitude may be negative (a pull along
  // the force direction) while the contact's total normal force stays above
  // min_hand_normal_force.
  [[nodiscard]] logs::Status synthesize(const Eigen::Isometry3d& X_WO, HfvcCommand& command,
                                        HfvcStepReport& report);

  [[nodiscard]] const HfvcOptions& options() const { return options_; }
  [[nodiscard]] const HfvcTask& task() const { return task_; }
  // The floor of the hand's total normal force in the force QP (N), for the task's object.
  [[nodiscard]] double hand_normal_force_floor() const;
  // The contacts of the last step (or of the task, before the first step).
  [[nodiscard]] const std::vector<EnvironmentContact>& contacts() const { return contacts_; }

 private:
  logs::Status velocity_step(const Eigen::Isometry3d& X_WO, HfvcStepReport& report);
  logs::Status force_step(const Eigen::Isometry3d& X_WO, HfvcStepReport& report);
  // The split's basis T (rows: velocity directions first); returns their count.
  int maximal_split(const Eigen::Isometry3d& X_WO, const HfvcStepReport& report, Matrix6d& T) const;
  int minimal_split(const Eigen::Isometry3d& X_WO, Matrix6d& T) const;

  HfvcOptions options_;
  std::unique_ptr<internal::IpoptQp> velocity_qp_, force_qp_;
  std::unique_ptr<internal::ForceQpWorkspace> force_workspace_;
  bool has_task_ = false;
  double mass_ = 0.0;
  Eigen::Matrix3d inertia_O_ = Eigen::Matrix3d::Zero();
  double length_ = 0.1;  // m, weighs rotation against translation
  std::vector<EnvironmentContact> contacts_;
  Eigen::Vector3d p_OH_ = Eigen::Vector3d::Zero(), n_OH_ = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d X_WG_ = Eigen::Isometry3d::Identity();
  double patch_ = 0.0;
  HfvcTask task_;
  ObjectPrimitive object_;
  std::vector<EnvironmentPlane> planes_;
  ContactModeOptions modes_;
  HfvcSplit split_ = HfvcSplit::kMaximal;
};

}  // namespace pivot
