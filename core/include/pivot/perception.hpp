// Perception (paper appendix A): segments a fused world-frame cloud of a shelf scene into the shelf
// (environment planes) and one object, fits a cuboid and a cylinder to the object, keeps the better
// fit, and lists contact candidates between the object's surface and the shelf planes.
//
// Frames and units: world W, z up, metres, radians. The object frame O sits at the primitive's
// centre with its axes along the primitive's principal axes (a cylinder's symmetry axis is O z).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"
#include "pivot/tsdf.hpp"

namespace pivot {

namespace internal {
struct PerceptionScratch;
}

enum class PrimitiveType { kCuboid, kCylinder };

// A fitted (or true) object. dimensions: a cuboid's full sizes along O x, y, z; a cylinder's
// (diameter, diameter, height) with its axis along O z. confidence in [0, 1]: 1 - (residual of the
// chosen fit / residual of the other), 0 when the two fit equally well.
struct ObjectPrimitive {
  PrimitiveType type = PrimitiveType::kCuboid;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  double confidence = 0.0;
};

// kMiddleWall: one face of an internal divider across the shelf (each face is its own plane).
enum class PlaneRole { kFloor, kLeftWall, kRightWall, kBackWall, kMiddleWall };

// A planar environment constraint: points p on it satisfy normal_W · p_W = offset. normal_W is a
// unit vector pointing into the free space of the shelf. The plane's supported patch is the
// rectangle centre_W ± half_size(0) axis_u_W ± half_size(1) axis_v_W (axes in the plane, unit).
struct EnvironmentPlane {
  PlaneRole role = PlaneRole::kFloor;
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_u_W = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_v_W = Eigen::Vector3d::UnitY();
  Eigen::Vector2d half_size = Eigen::Vector2d::Zero();
  int inlier_count = 0;
  double rms_residual = 0.0;  // metres, of the least-squares fit on the inliers
  // Metres: the robust standard deviation of the points about the plane (1.4826 × the median
  // absolute residual within PerceptionOptions::noise_window); its band is 3 × this, clamped.
  double noise = 0.0;
};

// A point on the fitted primitive's surface near an environment plane.
struct ContactCandidate {
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();
  int plane_index = -1;     // into PerceptionResult::planes
  double distance = 0.0;    // signed distance to the plane (positive in free space), metres
  bool in_contact = false;  // |distance| <= PerceptionOptions::contact_distance
};

struct PerceptionDiagnostics {
  int input_points = 0;
  int dropped_non_finite = 0;      // NaN/inf points, dropped before anything else
  int object_clusters = 0;         // clusters with at least min_object_points points
  std::vector<int> cluster_sizes;  // every object cluster, largest first (noise clusters too)
  double shelf_yaw = 0.0;          // yaw of the fitted scene box (shelf x along its opening)
  double cuboid_residual = 0.0;    // mean distance of object points to the fitted surface, metres
  double cylinder_residual = 0.0;
  double shape_margin = 0.0;    // 1 - (chosen fit's residual / the other's)
  double inlier_share = 0.0;    // object points within max(3 mm, 2.5 × floor_noise) of the surface
  int points_with_normals = 0;  // object points with a planar neighbourhood
  int reduced_points = 0;       // points after reduction to reduce_voxel (0: not reduced)
  double floor_tilt = 0.0;      // radians between the floor's normal and W z (levelled if > 0.5°)
  double floor_noise = 0.0;     // metres: the floor points' robust standard deviation (MAD)
  int sparse_points = 0;        // flying pixels and specks dropped (sparse_neighbours)
  int plane_noise_clusters = 0;  // clusters hugging a shelf plane, returned to the environment
  int floating_clusters = 0;     // clusters above half the scene's height (a top board's edge)
  std::vector<std::string> warnings;
};

// Thresholds; all distances in metres.
struct PerceptionOptions {
  int min_points = 200;                 // finite points needed at all
  double max_extent = 20.0;             // larger clouds are taken for a unit mistake
  // A cloud of more than reduce_above points (a raw cloud: pivot's own capture gives ~65k) is
  // first reduced to one point per reduce_voxel cube (PCL's VoxelGrid, the centroid of each), so
  // that every point-count threshold below means the same density; indices in the result still
  // refer to the input points (every point of a cube gets the cube's class). 0 turns it off.
  int reduce_above = 100000;
  double reduce_voxel = 0.003;
  // The floor's normal may be this far (radians, 5°) from W z: the cloud is levelled from the
  // floor plane first (a rig's world calibration off by a few degrees); beyond it, an error.
  double max_floor_tilt = 0.087;
  // floor band: 3 × the floor points' robust standard deviation (1.4826 × the median absolute
  // residual within noise_window of the plane), clamped to [wall_threshold_min, floor_threshold];
  // walls and a divider's faces the same, clamped to [wall_threshold_min, wall_threshold_max].
  double floor_threshold = 0.012;
  double noise_window = 0.015;
  double wall_threshold_max = 0.012;
  double wall_threshold_min = 0.0025;
  double max_wall_thickness = 0.035;    // inner wall faces are searched this far into the box
  int min_plane_points = 150;           // a wall needs this many inliers to be reported
  double max_wall_tilt = 0.35;          // radians (20°): a wall's normal against the box side's
  double min_wall_coverage = 0.5;       // share of the box side's length (2 cm bins) with inliers
  double cluster_distance = 0.012;      // voxel size of the object connectivity grid
  int min_object_points = 80;           // smaller clusters are noise (counted, ignored)
  // A cluster whose points (95 %) lie within plane_noise_bands × a plane's band of that plane is
  // the plane's noise, not an object (Gaussian noise beyond a 3σ band stays within 4.8σ; a 9 mm box
  // rises above 1.6 × a 4.5 mm band).
  double plane_noise_bands = 1.6;
  // A point off the shelf with fewer than sparse_neighbours others within sparse_radius is a flying
  // pixel or a speck and is dropped (0 turns it off).
  int sparse_neighbours = 3;
  double sparse_radius = 0.006;
  bool allow_multiple_objects = false;  // true: keep the largest cluster and warn
  // The scene is known to hold one object (a task's): every cluster of at least min_object_points
  // points is a piece of it (a toppled object split in two by its own shadow) and all are fitted
  // together, with a warning. Takes precedence over allow_multiple_objects.
  bool merge_object_clusters = false;
  double normal_radius = 0.012;         // neighbourhood for PCA normals
  double normal_cluster_angle = 0.26;   // radians (15°), sign-insensitive normal clustering
  double contact_spacing = 0.01;        // grid on the primitive's surface
  double contact_candidate_distance = 0.005;
  double contact_distance = 0.002;
  // The shelf's open front faces this point (the robot); used only when no back wall is found.
  Eigen::Vector3d p_W_front = Eigen::Vector3d(0.0, -0.25, 0.0);
};

struct PerceptionResult {
  ObjectPrimitive object;
  ObjectPrimitive cuboid_fit;  // both fits, for inspection
  ObjectPrimitive cylinder_fit;
  // Floor first, then the walls that were found, then a divider's two faces (kMiddleWall).
  std::vector<EnvironmentPlane> planes;
  std::vector<int> object_indices;       // into the input span
  std::vector<int> environment_indices;  // into the input span
  std::vector<ContactCandidate> contacts;
  PerceptionDiagnostics diagnostics;
};

// The Data of perception: every buffer perceive() works in, built once and reused across calls.
// After a first call, perceive() on a scene with no more points than before (and no more planes,
// contacts, clusters) allocates nothing, provided the same PerceptionResult is passed again (its
// vectors keep their capacity); only messages allocate (an error Status, a diagnostics warning).
// Moves; does not copy. Not for use by two threads at once.
class PerceptionWorkspace {
 public:
  PerceptionWorkspace();
  ~PerceptionWorkspace();
  PerceptionWorkspace(const PerceptionWorkspace&) = delete;
  PerceptionWorkspace& operator=(const PerceptionWorkspace&) = delete;
  PerceptionWorkspace(PerceptionWorkspace&&) noexcept;
  PerceptionWorkspace& operator=(PerceptionWorkspace&&) noexcept;

  // Depth-image input (perceive_depth): the fusion volume and the cloud extracted from it, world
  // frame; PerceptionResult's indices then index fused_points_W.
  TsdfVolume volume;
  std::vector<Eigen::Vector3f> fused_points_W, fused_normals_W;

  // perceive()'s own buffers (internal).
  [[nodiscard]] internal::PerceptionScratch& scratch() { return *scratch_; }

 private:
  std::unique_ptr<internal::PerceptionScratch> scratch_;
};

// Segments and fits one scene, a fused world-frame cloud (metres, z up). Returns an error naming
// the problem for: an empty cloud, too few finite points, a cloud spanning more than max_extent
// (units), no floor, a floor tilted more than max_floor_tilt, no object, more than one object
// (unless allow_multiple_objects), or an estimate that cannot be right (a side longer than the
// shelf's box, an object whose bottom is below the floor). On error `result` holds what was found
// so far. Indices in `result` refer to points_W. A tilted floor is levelled first; the result is
// in points_W's frame all the same.
[[nodiscard]] logs::Status perceive(std::span<const Eigen::Vector3f> points_W,
                                    const PerceptionOptions& options,
                                    PerceptionWorkspace& workspace, PerceptionResult& result);

// The same with a workspace of its own (allocates per call).
[[nodiscard]] logs::Status perceive(std::span<const Eigen::Vector3f> points_W,
                                    const PerceptionOptions& options, PerceptionResult& result);

// Depth images with known camera poses and intrinsics (tsdf.hpp): fuses them into
// workspace.volume (TSDF), extracts workspace.fused_points_W, then perceives that cloud. Errors:
// those of fuse_depth_frames (no frames, a bad frame named by its index, bad volume options), then
// those of perceive.
[[nodiscard]] logs::Status perceive_depth(std::span<const DepthFrame> frames,
                                          const TsdfOptions& fusion,
                                          const PerceptionOptions& options,
                                          PerceptionWorkspace& workspace, PerceptionResult& result);

// Smallest rotation angle (radians) between two cuboid frames over the box's 24 proper symmetries
// (signed axis permutations with determinant +1), i.e. ignoring how each fit labels its axes.
[[nodiscard]] double cuboid_rotation_error(const Eigen::Matrix3d& R_WA,
                                           const Eigen::Matrix3d& R_WB);

// Angle (radians, in [0, π/2]) between two cylinder axes (O z of each), sign-insensitive.
[[nodiscard]] double cylinder_axis_error(const Eigen::Matrix3d& R_WA, const Eigen::Matrix3d& R_WB);

// Error of an estimate against the truth. For cuboids the estimate's axes are paired with the
// truth's by the symmetry that minimises the rotation error, and dimensions compared in that
// pairing; for cylinders diameter and height are compared. dimension_error = estimate - truth per
// truth axis (x, y, z). type_matches is false when the types differ (then only position is
// meaningful).
struct PrimitiveError {
  bool type_matches = false;
  double rotation_error = 0.0;  // radians
  double position_error = 0.0;  // metres, between the two centres
  Eigen::Vector3d dimension_error = Eigen::Vector3d::Zero();
  double max_dimension_error = 0.0;  // max |dimension_error|
};
[[nodiscard]] PrimitiveError compare_primitives(const ObjectPrimitive& estimate,
                                                const ObjectPrimitive& truth);

}  // namespace pivot
