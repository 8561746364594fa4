// Pick-and-place parameters (paper appendix D.1): antipodal grasps of the Franka Hand on the
// perceived primitive, times placement poses on a grid over the shelf floor in the current and the
// neighbouring stable poses with planar rotations, after the geometric filters that need no robot.
// The robot's own checks (inverse kinematics, the arm's collisions) come through a predicate that
// the caller supplies (sim::pick_place_reachability for the simulated Panda). docs/pick_place.md.
//
// Frames and units: world W (z up); the object frame O of ObjectPrimitive; the shelf axes of
// EnvironmentAxes (x_W along the opening, y_W from the open front into the shelf, z_W up); the
// hand's TCP frame G (panda_hand_tcp): the fingers close along ±G y, the hand approaches along +G z
// (from the flange towards the TCP), the TCP lies midway between the finger pads. Metres, radians,
// newtons.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"

namespace pivot {

// The Franka Hand's published stroke: 0.08 m between the fingers fully open (Franka Emika,
// "Franka Hand" datasheet: 80 mm stroke, 40 mm per finger).
inline constexpr double kFrankaHandMaxOpening = 0.08;

struct PickPlaceParameter {
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();  // grasp: the TCP in the object frame O
  double width = 0;  // m, the object's width across the fingers at this grasp
  Eigen::Isometry3d X_WO_place = Eigen::Isometry3d::Identity();  // the object's placement (world)
  int grasp_index = -1, placement_index = -1;  // into the generated grasp and placement lists
  // m the carry lifts the object above its pick pose: at least PickPlaceOptions::lift_height, more
  // where turning the object on the way would sweep it through the floor.
  double lift = 0;
};

// One antipodal grasp: the TCP in O, the width across the fingers, and what it grasps.
struct Grasp {
  Eigen::Isometry3d X_OG = Eigen::Isometry3d::Identity();
  double width = 0;              // m
  int closing_axis = 0;          // the O axis the fingers close along (0 x, 1 y, 2 z)
  bool across_diameter = false;  // cylinders: across the diameter (else along the axis)
};

struct PickPlaceOptions {
  double max_opening = kFrankaHandMaxOpening;  // m, the hand's stroke
  double min_width = 0.005;                    // m: thinner objects are not grasped
  double finger_clearance = 0.005;             // m the fingers open beyond the width on each side
  // Grasp depth: the TCP lies this far inside the face the hand approaches (cuboids, and cylinders
  // grasped along the axis), at most half the object; cylinders across the diameter are grasped on
  // their axis.
  double grasp_depth = 0.02;
  // Approach directions the shelf allows: into the shelf (−n_W · y_W of the face approached) within
  // this angle of y_W, or from above within top_approach_angle of −z_W.
  double front_approach_angle = 1.0471975511965976;  // 60°
  double top_approach_angle = 0.5235987755982988;    // 30°
  int cylinder_approaches = 12;                      // approach directions around a cylinder's axis
  double approach_distance = 0.08;  // m the hand moves straight along G z onto the grasp
  // Finger pads (each a box in G: x across the finger, y its thickness, z along the approach) and
  // the palm, for the checks against the environment planes and the object.
  Eigen::Vector3d pad_size{0.02, 0.008, 0.018};
  Eigen::Vector3d palm_size{0.065, 0.20, 0.06};  // centred at z = −palm_offset in G
  double palm_offset = 0.0734;  // m from the TCP back to the palm's centre (URDF: 0.1034 − 0.03)
  // Placements: a grid of this spacing over the floor's patch, kept clear of the patch's edges by
  // the object's half extent plus placement_margin; each in the current and the neighbouring stable
  // poses, turned by each planar rotation (rad, about z_W) from the stable pose's orientation.
  double grid_spacing = 0.06;
  double placement_margin = 0.005;
  std::vector<double> planar_rotations{-0.7853981633974483, 0.0, 0.7853981633974483};
  double drop_height = 0.002;  // m above the floor where the object is released
  // The carry between them: the hand lifts the object, moves in a straight line (position linear,
  // orientation slerped) to above the placement and lowers it. The lift is lift_height or more:
  // enough that the object, turned on the way, stays carry_clearance above the floor at 20 poses
  // along the line; a parameter whose lifted object would rise within carry_clearance of the top of
  // the walls' patches is dropped. `reachable` is also asked at carry_checks evenly spaced poses
  // along the straight part (0: not asked). The simulator's execution follows the same path.
  double lift_height = 0.02;
  double carry_clearance = 0.005;
  int carry_checks = 3;
  double intersection_tolerance = 0.001;  // m of allowed penetration (object, pads, palm)
  // For a planner: more placements to try after the grid's (its goal, say), kept where the object
  // fits there like the grid's; and at most one parameter per placement (the first grasp, in
  // generation order, that passes every check), which is all a search that keeps one action per
  // successor needs and saves the predicate's calls for the other grasps.
  std::vector<Eigen::Isometry3d> extra_placements;
  bool one_grasp_per_placement = false;
  // Optional: a (grasp pose at the pick X_WG, placement X_WO) pair the caller rules out, such as
  // one whose arm path it already found blocked; skipped before the predicate is asked, so that
  // one_grasp_per_placement takes the next grasp that passes for that placement.
  std::function<bool(const Eigen::Isometry3d& X_WG_pick, const Eigen::Isometry3d& X_WO_place)>
      exclude;
};

// The antipodal grasps of the primitive at its pose primitive.X_WO (filtered by the approach
// directions, the width, and the pads and palm against the planes at the pick), without the robot.
// Cuboids: each pair of opposite faces no wider than max_opening − 2 finger_clearance, approached
// through each of the four other faces with the TCP grasp_depth inside it, at five offsets along
// the face's free direction (G x: 0, ±q/2, ±q, q = half the face's extent less half a pad), both
// finger orders (G rotated by π about G z). Cylinders: across the diameter from
// cylinder_approaches directions around the axis (the TCP on the axis, at the five offsets along
// it) and through each cap, and along the axis where the height fits, both finger orders. Errors:
// bad dimensions or pose, bad options, no floor plane.
[[nodiscard]] logs::Status generate_grasps(const ObjectPrimitive& object,
                                           std::span<const EnvironmentPlane> planes,
                                           const PickPlaceOptions& options,
                                           std::vector<Grasp>& out);

// The placements of the primitive: grid × {current, neighbouring stable poses} × planar rotations,
// resting drop_height above the floor, minus those that penetrate the environment
// (environment_penetration > intersection_tolerance). Same errors.
[[nodiscard]] logs::Status generate_placements(const ObjectPrimitive& object,
                                               std::span<const EnvironmentPlane> planes,
                                               const PickPlaceOptions& options,
                                               std::vector<Eigen::Isometry3d>& out);

// Grasps × placements after the geometric filters that need no robot (at the placement: the
// approach still from the opening or above, pads and palm clear of the planes); `reachable`
// (optional: empty keeps everything) is asked for every grasp pose X_WG at the pick (once per
// grasp), at the place and at carry_checks poses of the carry between them, and filters what the
// arm cannot reach or what collides. Same errors.
[[nodiscard]] logs::Status generate_pick_place_parameters(
    const ObjectPrimitive& object, std::span<const EnvironmentPlane> planes,
    const PickPlaceOptions& options,
    const std::function<bool(const Eigen::Isometry3d& X_WG)>& reachable,
    std::vector<PickPlaceParameter>& out);

// Deepest penetration (m) of a box (full sizes, pose X_WB) into the planes, counting only corners
// whose projection lies on the plane's patch; ≤ 0 when clear. A divider (PlaneRole::kMiddleWall)
// is the slab between its two opposite faces (a lone face: a 1 cm slab behind it), penetrated by
// the overlap of the box's extent along the normal with the slab's, so that a box in the bay on
// either side is clear and one through the divider is not. For the hand's parts.
[[nodiscard]] double box_plane_penetration(const Eigen::Isometry3d& X_WB,
                                           const Eigen::Vector3d& size,
                                           std::span<const EnvironmentPlane> planes);

}  // namespace pivot
