// HFVC skill parameters (paper appendix B.1): object subgoal poses, robot contact points on the
// perceived primitive, and their cross product.
//
// Frames and units: world W (z up), the object frame O of ObjectPrimitive (centre, principal axes),
// the shelf frame S of the environment (x along the opening, y from the open front to the back,
// z up). Metres, radians.
#pragma once

#include <Eigen/Geometry>
#include <span>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"

namespace pivot {

// The principal directions of the environment's bounding box, from its planes: z_W the floor's
// normal, x_W along the side walls' normals (or in the back wall's plane), y_W = z × x pointing
// from the open front towards the back. p_W_floor: a point of the floor plane.
struct EnvironmentAxes {
  Eigen::Vector3d x_W = Eigen::Vector3d::UnitX();
  Eigen::Vector3d y_W = Eigen::Vector3d::UnitY();
  Eigen::Vector3d z_W = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d p_W_floor = Eigen::Vector3d::Zero();
};

// Errors: no floor plane, non-finite or non-unit normals.
[[nodiscard]] logs::Status environment_axes(std::span<const EnvironmentPlane> planes,
                                            EnvironmentAxes& out);

enum class SubgoalKind {
  kTranslate,  // same stable pose: a translation along ±x_S or ±y_S, then a planar rotation
  kRotate90,   // a neighbouring stable pose: 90° about a horizontal principal axis
};

// One object subgoal. For kTranslate, translation_W is the delta (its length is the object's
// extent along that direction) and planar_rotation the extra rotation about z_W through the
// subgoal's centre (−30°, 0 or +30°). For kRotate90, axis_W is the rotation axis (unit, horizontal)
// and angle ±π/2; the object tips over its bottom edge (rim point) on the side the top moves to,
// and, where a wall is in the way, ends flush against that wall; it rests on the floor.
// slot: the subgoal's index in the full, unfiltered list (0..15), stable across scenes so that
// logs and statistics can name it.
struct Subgoal {
  SubgoalKind kind = SubgoalKind::kTranslate;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d translation_W = Eigen::Vector3d::Zero();
  double planar_rotation = 0.0;
  Eigen::Vector3d axis_W = Eigen::Vector3d::Zero();
  double angle = 0.0;
  bool against_wall = false;  // kRotate90 that was moved to end flush against a wall
  int slot = -1;
};

// A robot contact point on the primitive's surface, in O, with the surface's outward normal there.
// face: cuboids 0..5 = +x, −x, +y, −y, +z, −z of O; cylinders 0 = side, 1 = top cap (+z of O),
// 2 = bottom cap.
struct RobotContactPoint {
  Eigen::Vector3d p_OC = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_O = Eigen::Vector3d::UnitX();
  int face = 0;
};

// Descriptive type of a parameter, for analysis only (statistics per type, log names), as the
// appendix defines them (D.2): where the contact faces (front: towards the opening, −y_S; top;
// side: anything else), and the motion: push (a translation with the contact normal within 45°
// of it), slide (a translation with the normal more orthogonal), pivot (a planar rotation, same
// stable pose), topple (a neighbouring stable pose).
enum class ContactSide { kFront, kTop, kSide };
enum class MotionType { kSlide, kPush, kPivot, kTopple };

struct HfvcParameter {
  Subgoal subgoal;
  RobotContactPoint contact;
  int subgoal_index = -1;  // into the generated (filtered) subgoal list
  int contact_index = -1;  // into the generated contact list
  ContactSide side = ContactSide::kFront;
  MotionType motion = MotionType::kPush;
};

struct ParameterOptions {
  double planar_rotation = 0.5235987755982988;  // ±30°
  double intersection_tolerance = 0.001;        // m: deeper penetration of a plane intersects
};

// Signed distance (m) by which the primitive at X_WO penetrates the environment: the largest
// depth of any of its surface extremes below a plane, counted only inside that plane's supported
// patch (extended by the primitive's size); 0 or negative when free. Also positive when the
// object's centre is not above the floor's patch (it would leave the shelf).
[[nodiscard]] double environment_penetration(const ObjectPrimitive& primitive,
                                             const Eigen::Isometry3d& X_WO,
                                             std::span<const EnvironmentPlane> planes);

// The object's up-pointing stable-pose label at X_WO: for cuboids the signed O axis closest to z_W
// (0..5 as the faces above, the face that points up), for cylinders 0 standing (axis within 45° of
// vertical) and 1 lying.
[[nodiscard]] int stable_pose(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO,
                              const Eigen::Vector3d& z_W = Eigen::Vector3d::UnitZ());

// The subgoals of B.1 for the primitive at primitive.X_WO: 4 translations × 3 planar rotations and
// the neighbouring stable poses (cuboids 4; standing cylinders 4 about the axes aligned with the
// shelf walls; lying cylinders 2, the ones that stand it up), minus those whose penetration exceeds
// options.intersection_tolerance. Errors: a non-finite pose or dimensions, dimensions not positive,
// those of environment_axes.
[[nodiscard]] logs::Status generate_subgoals(const ObjectPrimitive& primitive,
                                             std::span<const EnvironmentPlane> planes,
                                             const ParameterOptions& options,
                                             std::vector<Subgoal>& out);

// Robot contact points from an even grid on the primitive's surface: cuboids 24 (a 2 × 2 grid on
// each face, at ±1/4 of the face's sides), cylinders 46 (32 on the side: 8 around × 4 heights;
// 7 on each cap: the centre and 6 around at half the radius). Errors: bad dimensions.
[[nodiscard]] logs::Status generate_contact_points(const ObjectPrimitive& primitive,
                                                   std::vector<RobotContactPoint>& out);

// Every (subgoal, contact point) pair with its descriptive type.
[[nodiscard]] logs::Status generate_parameters(const ObjectPrimitive& primitive,
                                               std::span<const EnvironmentPlane> planes,
                                               const ParameterOptions& options,
                                               std::vector<HfvcParameter>& out);

// Every (subgoal, contact point) pair of the given subgoals, typed as generate_parameters types
// them (subgoal_index indexes `subgoals`). Errors: bad dimensions, those of environment_axes.
[[nodiscard]] logs::Status parameters_for_subgoals(const ObjectPrimitive& primitive,
                                                   std::span<const EnvironmentPlane> planes,
                                                   std::span<const Subgoal> subgoals,
                                                   std::vector<HfvcParameter>& out);

// Half the primitive's extent along a world direction: its support distance from the centre
// (cuboids: the box's half dimensions projected; cylinders: half the height along the axis and
// the radius across it).
[[nodiscard]] double primitive_half_extent(const ObjectPrimitive& primitive,
                                           const Eigen::Vector3d& direction_W);

// The goal-directed subgoal the planner adds to B.1's (docs/planner.md): not one of the paper's.
// B.1's translations move an object by its whole extent and its rotations by 30°, so alone they
// rarely end within a goal's 1.5 cm; this one slides the object straight along the floor to the
// goal's position and turns it to the goal's symmetric equivalent nearest the start; a goal
// farther than max_distance gets a subgoal that far towards it, turned in proportion.
inline constexpr int kGoalSubgoalSlot = 16;
struct GoalSubgoalOptions {
  double max_distance = 0.15;                // m
  double max_rotation = 0.7853981633974483;  // rad (45°)
};
// False (and `out` untouched) when the goal is in another stable pose, needs more rotation than
// max_rotation, is where the object already is, or the subgoal penetrates the environment.
[[nodiscard]] bool goal_subgoal(const ObjectPrimitive& primitive,
                                const Eigen::Isometry3d& X_WO_goal,
                                std::span<const EnvironmentPlane> planes,
                                const ParameterOptions& options,
                                const GoalSubgoalOptions& goal_options, Subgoal& out);

// Goal-directed topples (docs/planner.md; not the paper's), for a goal in a neighbouring stable
// pose: the resting poses from which B.1's quarter turn over a bottom edge lands the object on the
// goal (the goal tipped back over each of its own bottom edges), the slides that bring the object
// there (goal_subgoal towards each, slots kFirstGoalApproachSlot + i), and, once it is there, the
// tip itself onto the goal (slot kGoalToppleSlot). B.1's own topples land where the object
// happens to be, and a lying can or a flat box is harder to move to a goal than one standing.
inline constexpr int kFirstGoalApproachSlot = 17;  // .. + 3
inline constexpr int kGoalToppleSlot = 21;
// Whether a subgoal slot is one of the planner's goal-directed ones (not B.1's 0..15).
[[nodiscard]] inline bool goal_directed_slot(int slot) {
  return slot >= kGoalSubgoalSlot && slot <= kGoalToppleSlot;
}
struct PreTopplePose {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // resting, in the current stable pose
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitX();       // the tip from here onto the goal:
  double angle = 0.0;                                      // this turn about axis_W (±π/2)
};
// The pre-topple poses of X_WO_goal for the primitive (its dimensions and type; its own pose only
// for the stable pose they must share): the goal tipped back over each bottom edge (cuboids 4,
// a lying cylinder 2, a standing one 4), kept where the tip from there reproduces the goal (to
// 1 mm and 0.5°; none was pushed off a wall), the pose is in the primitive's current stable pose
// and clear of the environment (options.intersection_tolerance). Empty on bad input or when the
// goal is in the current stable pose.
[[nodiscard]] std::vector<PreTopplePose> pre_topple_poses(const ObjectPrimitive& primitive,
                                                          const Eigen::Isometry3d& X_WO_goal,
                                                          std::span<const EnvironmentPlane> planes,
                                                          const ParameterOptions& options);
// The goal-directed topple subgoals at the primitive's pose: where it lies within `near_position`
// and `near_rotation` of a pre-topple pose (over its symmetries), the tip onto the goal from where
// it is (kRotate90, slot kGoalToppleSlot); for each other pre-topple pose (at most 4), the slide
// towards it (goal_subgoal's rules: max_distance, max_rotation; slot kFirstGoalApproachSlot + i).
// Appended to `out`; nothing on bad input.
void goal_topple_subgoals(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO_goal,
                          std::span<const EnvironmentPlane> planes, const ParameterOptions& options,
                          const GoalSubgoalOptions& goal_options, std::vector<Subgoal>& out,
                          double near_position = 0.01, double near_rotation = 0.10471975511965977);

// "front-push", "top-pivot", ...: the type as a short name.
[[nodiscard]] std::string parameter_type_name(const HfvcParameter& parameter);

}  // namespace pivot
