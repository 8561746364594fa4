// Kinematics of a serial robot read from a URDF: an immutable RobotModel (the chain from a base
// link to a tip link, its joints, limits and collision shapes) and a RobotData workspace that
// forward kinematics, Jacobians and inverse kinematics write into. Works for any serial URDF chain;
// the Panda lives in sim/data/panda.urdf.
//
// Frames and units: metres, radians, seconds. X_AB maps B coordinates to A. W is the world, Base
// the base link, L any link, Tip the tip link. Each link's frame is its URDF frame: a joint's child
// link frame is the joint frame (URDF <origin> in the parent link frame) moved by the joint
// coordinate about or along the joint axis. Twists, wrenches and Jacobian rows are angular first,
// then linear: V = [omega; v].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

// The joint types pivot reads; URDF floating and planar joints are rejected on load.
enum class JointType : std::uint8_t { kRevolute, kContinuous, kPrismatic, kFixed };

// Position limits (rad or m), velocity (rad/s or m/s) and effort (N·m or N) limits of a joint.
// Continuous joints have infinite position limits; values the URDF leaves out are infinite.
struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double velocity = std::numeric_limits<double>::infinity();
  double effort = std::numeric_limits<double>::infinity();
};

// One joint: its child link's frame is X_PJ (in the parent link) times the motion about/along
// axis_J.
struct RobotJoint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;  // index into RobotModel::links
  int child_link = -1;   // index into RobotModel::links
  int q_index = -1;      // index into q; -1 for a fixed joint
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();  // unit axis in the joint frame
  JointLimits limits;
};

// Collision primitive kinds. URDF has no capsule: a URDF <cylinder radius="r" length="L"> collision
// is read as a capsule of radius r whose hemisphere centres lie L apart along the shape's z axis.
enum class ShapeKind : std::uint8_t { kBox, kSphere, kCapsule, kMesh };

// One collision shape in its link's frame.
struct CollisionShape {
  ShapeKind kind = ShapeKind::kBox;
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  // shape frame in the link frame
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();      // kBox: full side lengths
  double radius = 0;                                       // kSphere, kCapsule
  double length = 0;  // kCapsule: distance between the hemisphere centres, along the shape's z
  TriangleMesh mesh;  // kMesh: vertices in the shape frame, URDF scale applied
};

// One link: its collision shapes and, merged, the triangle mesh the cameras and renderer see.
struct RobotLink {
  std::string name;
  int parent_joint = -1;  // index into RobotModel::joints; -1 for the base link
  std::vector<CollisionShape> collisions;
  TriangleMesh collision_mesh;  // all shapes, in the link frame
};

// The immutable description built by load_robot_model. links[0] is the base; links[0 ..
// num_chain_links) run from the base to the tip in chain order, followed by links rigidly attached
// (by fixed joints, recursively) to chain links, such as a hand's other frames; side branches
// behind a movable joint (gripper fingers) are not part of the model. joints[k] has child link k +
// 1, so joints run in the same order. Copyable and movable.
struct RobotModel {
  std::string name;  // the URDF <robot name>
  std::vector<RobotLink> links;
  std::vector<RobotJoint> joints;
  int num_chain_links = 0;
  int tip_link = 0;                  // == num_chain_links - 1
  int nq = 0;                        // number of movable chain joints
  std::vector<int> joint_of_q;       // q index -> index into joints
  Eigen::VectorXd q_lower, q_upper;  // position limits per q index (±inf for continuous joints)

  // Index of the link or joint named `name`, or -1.
  [[nodiscard]] int link_index(std::string_view link_name) const;
  [[nodiscard]] int joint_index(std::string_view joint_name) const;
};

// Reads the URDF file and builds the chain from `base_link` down to `tip_link`. Mesh collisions are
// read with load_mesh, relative paths from the URDF's folder ("package://" is not resolved).
// Errors (the message names the file and what was wrong): unreadable file, malformed XML (with line
// and column), a model urdfdom rejects (its reasons, e.g. a number that is not a number, naming the
// joint), an unknown base or tip link, a tip that is not below the base, a chain joint that is
// floating, planar or a mimic, non-finite or inconsistent numbers (origins, axes, limits, shapes).
// Safe to call from several threads: the urdfdom parses (which swap console_bridge's handler) take
// turns.
Status load_robot_model(const std::string& urdf_path, const std::string& base_link,
                        const std::string& tip_link, RobotModel& out);
// The same from URDF text; relative mesh paths are read from `mesh_dir`.
Status load_robot_model_from_string(const std::string& urdf_xml, const std::string& base_link,
                                    const std::string& tip_link, RobotModel& out,
                                    const std::string& mesh_dir = ".");

// The mutable workspace of one model: poses, the tip Jacobian and the inverse-kinematics buffers.
// Built once from a model (which it does not reference); forward_kinematics, point_jacobian,
// compute_tip_jacobian and solve_ik (given a q_out of size nq) then run without heap allocation.
// (A q that is an Eigen expression rather than a vector may be evaluated into a temporary by
// Eigen::Ref.) Copyable and movable.
struct RobotData {
  RobotData() = default;
  explicit RobotData(const RobotModel& model);

  Eigen::Isometry3d X_WBase = Eigen::Isometry3d::Identity();  // where the base stands; set freely
  Eigen::VectorXd q;                    // the configuration of the last forward_kinematics
  std::vector<Eigen::Isometry3d> X_WL;  // pose of every link, indexed like RobotModel::links
  Eigen::Isometry3d X_WTip = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_WTip;  // 6 x nq, from compute_tip_jacobian

  // Inverse-kinematics workspace.
  Eigen::VectorXd ik_q, ik_dq, ik_best_q;
  Eigen::Matrix<double, 6, Eigen::Dynamic> ik_J;
  std::vector<std::uint8_t> ik_locked;
};

// True when `data` was built for `model` (sizes agree).
[[nodiscard]] bool check(const RobotModel& model, const RobotData& data);

// Poses of every link (data.X_WL) and of the tip (data.X_WTip) at q (size nq, rad or m), with the
// base at data.X_WBase. Aborts with a message if q has the wrong size.
void forward_kinematics(const RobotModel& model, RobotData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q);

// The 6 x nq geometric Jacobian of a point P fixed to link `link`, at world position p_WP, in the
// world frame: rows 0-2 angular velocity of the link, rows 3-5 linear velocity of P, so that
// [omega_W; v_WP] = J qdot. Columns of joints that do not move the link are zero. Needs a
// forward_kinematics at the same q first.
void point_jacobian(const RobotModel& model, const RobotData& data, int link,
                    const Eigen::Vector3d& p_WP,
                    Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J);
// point_jacobian of the tip origin into data.J_WTip, after forward_kinematics.
void compute_tip_jacobian(const RobotModel& model, RobotData& data);

// Options of the damped-least-squares inverse kinematics.
struct IkOptions {
  double position_tolerance = 1e-4;     // m
  double orientation_tolerance = 1e-3;  // rad, angle of the rotation error
  int max_iterations = 50;              // per attempt
  int max_restarts = 50;                // random restarts after the attempt from q_seed
  double min_damping = 1e-6;            // lambda^2 floor; lambda^2 = min_damping + |e|^2 / 2
  double max_step = 0.5;                // largest joint step per iteration (rad or m)
  std::uint32_t seed = 1;               // std::mt19937 seed of the restart configurations
};

// What solve_ik reached. Errors are those of the returned configuration.
struct IkResult {
  bool converged = false;
  double position_error = 0;     // m
  double orientation_error = 0;  // rad
  int iterations = 0;            // over all attempts
  int restarts = 0;              // random restarts used
};

// Damped-least-squares (Levenberg-Marquardt) inverse kinematics of the tip to X_WTip_target,
// starting from q_seed (clamped into the limits) and then from random in-limit configurations.
// Every step keeps q within [q_lower, q_upper]: joints at a limit whose step points out of range
// are locked and the step is recomputed without them. q_out (resized to nq if needed) gets the
// converged configuration, or the best one found; data holds forward_kinematics of q_out.
// Non-finite seed entries start from 0 (clamped); a non-finite target is not searched: the result
// is not converged, its errors are NaN and q_out is the clamped seed.
IkResult solve_ik(const RobotModel& model, RobotData& data, const Eigen::Isometry3d& X_WTip_target,
                  const Eigen::Ref<const Eigen::VectorXd>& q_seed, Eigen::VectorXd& q_out,
                  const IkOptions& options = {});

// The rotation vector (axis times angle, angle in [0, pi]) of R: the log map of SO(3).
[[nodiscard]] Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R);

// Every link with collision shapes as a world-placed Body (its merged collision mesh at data.X_WL),
// labelled Label::kRobot and named after the link, after forward_kinematics.
[[nodiscard]] std::vector<Body> collision_bodies(const RobotModel& model, const RobotData& data);

}  // namespace pivot::sim
