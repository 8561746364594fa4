// Pick-and-place parameters (pick_place.hpp): antipodal grasps, placements, their product.
#include "pivot/pick_place.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "pivot/skill_parameters.hpp"

namespace pivot {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

logs::Status check_object(const ObjectPrimitive& o) {
  if (!o.dimensions.allFinite() || !(o.dimensions.minCoeff() > 0))
    return logs::Status::error(
        "pick-place: the primitive's dimensions must be positive and finite");
  const Matrix3d R = o.X_WO.linear();
  if (!o.X_WO.matrix().allFinite() ||
      (R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0)
    return logs::Status::error("pick-place: the primitive's pose is not finite and rigid");
  return logs::Status::ok();
}

logs::Status check_options(const PickPlaceOptions& o) {
  const auto bad = [](const std::string& what) {
    return logs::Status::error("pick-place options: " + what);
  };
  const auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  const auto non_negative = [](double x) { return std::isfinite(x) && x >= 0; };
  if (!positive(o.max_opening)) return bad("max_opening must be positive");
  if (!non_negative(o.min_width) || !non_negative(o.finger_clearance))
    return bad("min_width and finger_clearance must be non-negative");
  if (!positive(o.grasp_depth)) return bad("grasp_depth must be positive");
  if (!(o.front_approach_angle >= 0 && o.front_approach_angle <= M_PI) ||
      !(o.top_approach_angle >= 0 && o.top_approach_angle <= M_PI))
    return bad("approach angles must be in [0, pi]");
  if (o.cylinder_approaches < 1 || o.cylinder_approaches > 360)
    return bad("cylinder_approaches must be in 1..360");
  if (!non_negative(o.approach_distance)) return bad("approach_distance must be non-negative");
  if (!o.pad_size.allFinite() || !(o.pad_size.minCoeff() > 0) || !o.palm_size.allFinite() ||
      !(o.palm_size.minCoeff() > 0) || !std::isfinite(o.palm_offset))
    return bad("pad_size and palm_size must be positive, palm_offset finite");
  if (!positive(o.grid_spacing)) return bad("grid_spacing must be positive");
  if (!non_negative(o.placement_margin) || !non_negative(o.drop_height) ||
      !non_negative(o.intersection_tolerance))
    return bad("placement_margin, drop_height and intersection_tolerance must be non-negative");
  for (double r : o.planar_rotations)
    if (!std::isfinite(r)) return bad("planar_rotations must be finite");
  if (o.planar_rotations.empty()) return bad("planar_rotations must not be empty");
  if (!non_negative(o.lift_height) || !non_negative(o.carry_clearance))
    return bad("lift_height and carry_clearance must be non-negative");
  if (o.carry_checks < 0 || o.carry_checks > 100) return bad("carry_checks must be in 0..100");
  return logs::Status::ok();
}

// The TCP frame from its approach (G z) and closing (G y) directions, both unit and orthogonal.
Isometry3d grasp_frame(const Vector3d& approach, const Vector3d& closing, const Vector3d& p) {
  Isometry3d X = Isometry3d::Identity();
  X.linear().col(0) = closing.cross(approach);
  X.linear().col(1) = closing;
  X.linear().col(2) = approach;
  X.translation() = p;
  return X;
}

// The same grasp with the fingers swapped: G turned by π about its z axis.
Isometry3d swapped(const Isometry3d& X_OG) {
  Isometry3d X = X_OG;
  X.linear().col(0) = -X_OG.linear().col(0);
  X.linear().col(1) = -X_OG.linear().col(1);
  return X;
}

// An approach the shelf allows: into the shelf from its opening, or from above.
bool approach_allowed(const Vector3d& a_W, const EnvironmentAxes& axes, const PickPlaceOptions& o) {
  return a_W.dot(axes.y_W) >= std::cos(o.front_approach_angle) - 1e-12 ||
         -a_W.dot(axes.z_W) >= std::cos(o.top_approach_angle) - 1e-12;
}

// Boxes overlap, by separating axes (full sizes; tolerance shrinks both).
bool boxes_overlap(const Isometry3d& X_WA, const Vector3d& size_a, const Isometry3d& X_WB,
                   const Vector3d& size_b, double tolerance) {
  const Matrix3d A = X_WA.linear(), B = X_WB.linear();
  const Vector3d d = X_WB.translation() - X_WA.translation();
  const Vector3d ha = (size_a / 2).array() - tolerance / 2,
                 hb = (size_b / 2).array() - tolerance / 2;
  std::array<Vector3d, 15> axes;
  int n = 0;
  for (int i = 0; i < 3; ++i) axes[n++] = A.col(i), axes[n++] = B.col(i);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) axes[n++] = A.col(i).cross(B.col(j));
  for (const Vector3d& l : axes) {
    if (l.squaredNorm() < 1e-12) continue;
    const double ra = (A.transpose() * l).cwiseAbs().dot(ha);
    const double rb = (B.transpose() * l).cwiseAbs().dot(hb);
    if (std::abs(d.dot(l)) > ra + rb) return false;
  }
  return true;
}

// The hand's parts in G: the two pads open around `width`, swept back along the approach, and
// the palm.
struct HandBox {
  Isometry3d X_GB;
  Vector3d size;
};
std::array<HandBox, 3> hand_boxes(double width, const PickPlaceOptions& o) {
  const double open = std::min(width + 2 * o.finger_clearance, o.max_opening);
  const double y = open / 2 + o.pad_size.y() / 2;
  const Vector3d pad = o.pad_size + Vector3d(0, 0, o.approach_distance);
  const double z = -o.approach_distance / 2;
  std::array<HandBox, 3> out;
  out[0] = {Isometry3d(Eigen::Translation3d(0, y, z)), pad};
  out[1] = {Isometry3d(Eigen::Translation3d(0, -y, z)), pad};
  out[2] = {Isometry3d(Eigen::Translation3d(0, 0, -o.palm_offset)), o.palm_size};
  return out;
}

// The hand at X_WG clear of the planes, and its palm clear of the object (in O).
bool hand_clear(const Isometry3d& X_WG, const Isometry3d& X_OG, double width,
                const ObjectPrimitive& object, std::span<const EnvironmentPlane> planes,
                const PickPlaceOptions& o) {
  const std::array<HandBox, 3> boxes = hand_boxes(width, o);
  for (const HandBox& b : boxes)
    if (box_plane_penetration(X_WG * b.X_GB, b.size, planes) > o.intersection_tolerance)
      return false;
  // The palm against the object's box (a cylinder's bounding box: conservative).
  const HandBox& palm = boxes[2];
  return !boxes_overlap(Isometry3d::Identity(), object.dimensions, X_OG * palm.X_GB, palm.size,
                        o.intersection_tolerance);
}

// TCP offsets along a face's free direction (G x) that keep the pads on it: 0, ±q/2, ±q with q
// the face's half extent less half a pad (a low TCP would put the palm through the floor).
std::vector<double> face_offsets(double extent, const PickPlaceOptions& o) {
  const double q = extent / 2 - o.pad_size.x() / 2;
  if (!(q > 1e-6)) return {0.0};
  return {0.0, -q / 2, q / 2, -q, q};
}

void cuboid_grasps(const ObjectPrimitive& object, const PickPlaceOptions& o,
                   std::vector<Grasp>& out) {
  const Vector3d& dims = object.dimensions;
  for (int k = 0; k < 3; ++k) {
    const double width = dims[k];
    if (width > o.max_opening - 2 * o.finger_clearance || width < o.min_width) continue;
    for (int j = 0; j < 3; ++j) {
      if (j == k) continue;
      for (double s : {1.0, -1.0}) {
        const Vector3d n = s * Vector3d::Unit(j);  // the face approached, outward
        const double depth = std::min(o.grasp_depth, dims[j] / 2);
        const int t = 3 - j - k;  // the face's free direction, G x
        for (double offset : face_offsets(dims[t], o)) {
          const Vector3d p = n * (dims[j] / 2 - depth) + offset * Vector3d::Unit(t);
          const Isometry3d X_OG = grasp_frame(-n, Vector3d::Unit(k), p);
          out.push_back({X_OG, width, k, false});
          out.push_back({swapped(X_OG), width, k, false});
        }
      }
    }
  }
}

void cylinder_grasps(const ObjectPrimitive& object, const PickPlaceOptions& o,
                     std::vector<Grasp>& out) {
  const double d = object.dimensions.x(), h = object.dimensions.z(), r = d / 2;
  const double max_width = o.max_opening - 2 * o.finger_clearance;
  const int n = o.cylinder_approaches;
  const auto fits = [&](double w) { return w <= max_width && w >= o.min_width; };
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * i / n;
    const Vector3d radial(std::cos(phi), std::sin(phi), 0),
        around(-std::sin(phi), std::cos(phi), 0);
    if (fits(d)) {
      // Across the diameter from the side, the TCP on the axis (the closing line through it), at
      // heights along it.
      for (double offset : face_offsets(h, o)) {
        const Isometry3d side = grasp_frame(-radial, around, offset * Vector3d::UnitZ());
        out.push_back({side, d, 0, true});
        out.push_back({swapped(side), d, 0, true});
      }
      // Across the diameter through a cap, the TCP grasp_depth inside it.
      for (double s : {1.0, -1.0}) {
        const double depth = std::min(o.grasp_depth, h / 2);
        const Isometry3d cap =
            grasp_frame(-s * Vector3d::UnitZ(), radial, s * Vector3d::UnitZ() * (h / 2 - depth));
        out.push_back({cap, d, 0, true});
      }
    }
    if (fits(h)) {
      // Along the axis from the side, the TCP grasp_depth inside the side.
      const double depth = std::min(o.grasp_depth, r);
      const Isometry3d along = grasp_frame(-radial, Vector3d::UnitZ(), radial * (r - depth));
      out.push_back({along, h, 2, false});
      out.push_back({swapped(along), h, 2, false});
    }
  }
}

// The rotation with O axis k pointing along s·z_W, keeping the heading of the next axis.
Matrix3d rest_orientation(const Matrix3d& R, int k, double s, const EnvironmentAxes& axes) {
  const int m = (k + 1) % 3, l = (k + 2) % 3;
  Matrix3d out;
  out.col(k) = s * axes.z_W;
  Vector3d cm = R.col(m) - R.col(m).dot(axes.z_W) * axes.z_W;
  if (cm.norm() < 1e-6) cm = R.col(l).cross(out.col(k));
  out.col(m) = cm.normalized();
  out.col(l) = out.col(k).cross(out.col(m));
  return out;
}

// Half extent of the object along a world direction u at orientation R.
double half_extent(const ObjectPrimitive& object, const Matrix3d& R, const Vector3d& u) {
  const Vector3d u_O = R.transpose() * u;
  if (object.type == PrimitiveType::kCuboid) return 0.5 * u_O.cwiseAbs().dot(object.dimensions);
  const double c = std::min(1.0, std::abs(u_O.z()));
  return 0.5 * (c * object.dimensions.z() + std::sqrt(1 - c * c) * object.dimensions.x());
}

// The current stable pose and its neighbours (±90° about each of its horizontal principal axes),
// snapped upright.
std::vector<Matrix3d> stable_orientations(const ObjectPrimitive& object,
                                          const EnvironmentAxes& axes) {
  const Matrix3d R0 = object.X_WO.linear();
  const Vector3d z_O = R0.transpose() * axes.z_W;
  int k = 0;
  z_O.cwiseAbs().maxCoeff(&k);
  if (object.type == PrimitiveType::kCylinder && std::abs(z_O.z()) >= std::sqrt(0.5)) k = 2;
  if (object.type == PrimitiveType::kCylinder && std::abs(z_O.z()) < std::sqrt(0.5)) {
    // Lying: the axis horizontal, the axis' heading kept.
    Matrix3d R;
    R.col(2) = (R0.col(2) - R0.col(2).dot(axes.z_W) * axes.z_W).normalized();
    R.col(0) = axes.z_W;
    R.col(1) = R.col(2).cross(R.col(0));
    std::vector<Matrix3d> out{R};
    out.push_back(rest_orientation(R0, 2, 1.0, axes));  // standing up
    return out;
  }
  const Matrix3d rest = rest_orientation(R0, k, z_O(k) >= 0 ? 1.0 : -1.0, axes);
  std::vector<Matrix3d> out{rest};
  for (const Vector3d axis : {rest.col((k + 1) % 3), rest.col((k + 2) % 3)})
    for (double angle : {M_PI / 2, -M_PI / 2}) {
      out.push_back(Eigen::AngleAxisd(angle, axis).toRotationMatrix() * rest);
      // A standing cylinder lies the same way turned by ±90° about an axis: keep one per axis.
      if (object.type == PrimitiveType::kCylinder) break;
    }
  return out;
}

const EnvironmentPlane* find_floor(std::span<const EnvironmentPlane> planes) {
  for (const EnvironmentPlane& p : planes)
    if (p.role == PlaneRole::kFloor) return &p;
  return nullptr;
}

// The hand's pose a share s of the way along the carry from above the pick to above the place.
Isometry3d carry_pose(const Isometry3d& X_WG_pick, const Isometry3d& X_WG_place, double s,
                      const EnvironmentAxes& axes, double lift) {
  Isometry3d X = Isometry3d::Identity();
  X.translation() =
      (1 - s) * X_WG_pick.translation() + s * X_WG_place.translation() + lift * axes.z_W;
  X.linear() = Eigen::Quaterniond(X_WG_pick.linear())
                   .slerp(s, Eigen::Quaterniond(X_WG_place.linear()))
                   .normalized()
                   .toRotationMatrix();
  return X;
}

// Height (m) of the walls' patches above the floor plane, or infinity without walls.
double wall_top(std::span<const EnvironmentPlane> planes, const EnvironmentPlane& floor) {
  double top = -std::numeric_limits<double>::infinity();
  for (const EnvironmentPlane& p : planes) {
    if (p.role == PlaneRole::kFloor) continue;
    const Vector3d& n = floor.normal_W;
    top = std::max(top, n.dot(p.centre_W) - floor.offset +
                            p.half_size.x() * std::abs(n.dot(p.axis_u_W)) +
                            p.half_size.y() * std::abs(n.dot(p.axis_v_W)));
  }
  return std::isfinite(top) ? top : std::numeric_limits<double>::infinity();
}

// The carry's lift: lift_height, or more where the object turned along the straight carry would
// come within carry_clearance of the floor. Negative when the lifted object would reach within
// carry_clearance of the walls' top.
double carry_lift(const ObjectPrimitive& object, const Isometry3d& X_OG,
                  const Isometry3d& X_WG_pick, const Isometry3d& X_WG_place,
                  const EnvironmentAxes& axes, const EnvironmentPlane& floor, double top,
                  const PickPlaceOptions& o) {
  constexpr int kSamples = 20;
  const Isometry3d X_GO = X_OG.inverse();
  double lift = o.lift_height, highest = -std::numeric_limits<double>::infinity();
  std::array<double, kSamples + 1> centre, half;
  for (int i = 0; i <= kSamples; ++i) {
    const Isometry3d X_WO =
        carry_pose(X_WG_pick, X_WG_place, static_cast<double>(i) / kSamples, axes, 0.0) * X_GO;
    centre[i] = floor.normal_W.dot(X_WO.translation()) - floor.offset;
    half[i] = half_extent(object, X_WO.linear(), floor.normal_W);
    lift = std::max(lift, o.carry_clearance - (centre[i] - half[i]));
  }
  for (int i = 0; i <= kSamples; ++i) highest = std::max(highest, centre[i] + half[i] + lift);
  return highest > top - o.carry_clearance ? -1.0 : lift;
}

// Grid coordinates over [−range, range] with the given spacing, centred on 0.
std::vector<double> grid(double range, double spacing) {
  std::vector<double> out;
  if (range < 0) return out;
  const int n = static_cast<int>(std::floor(range / spacing + 1e-9));
  for (int i = -n; i <= n; ++i) out.push_back(i * spacing);
  return out;
}

}  // namespace

double box_plane_penetration(const Isometry3d& X_WB, const Vector3d& size,
                             std::span<const EnvironmentPlane> planes) {
  constexpr double kLoneDividerThickness = 0.01;  // m: the thinnest board the shelves are built of
  std::array<Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c)
    corners[c] = X_WB * Vector3d((c & 1 ? 0.5 : -0.5) * size.x(), (c & 2 ? 0.5 : -0.5) * size.y(),
                                 (c & 4 ? 0.5 : -0.5) * size.z());
  const auto over_patch = [](const EnvironmentPlane& plane, const Vector3d& p) {
    const Vector3d q = p - plane.centre_W;
    return std::abs(q.dot(plane.axis_u_W)) <= plane.half_size.x() &&
           std::abs(q.dot(plane.axis_v_W)) <= plane.half_size.y();
  };
  double worst = -std::numeric_limits<double>::infinity();
  for (const EnvironmentPlane& plane : planes) {
    // A divider's face bounds a slab together with its opposite face, not a half-space: the box
    // penetrates by the overlap of its extent along the normal with the slab's (a box on the far
    // side of the divider is clear; one straddling it is not). A face seen without its opposite
    // one bounds a slab of kLoneDividerThickness.
    if (plane.role == PlaneRole::kMiddleWall) {
      double back = plane.offset - kLoneDividerThickness;  // the slab's far side, along the normal
      for (const EnvironmentPlane& other : planes)
        if (other.role == PlaneRole::kMiddleWall && other.normal_W.dot(plane.normal_W) < -0.9)
          back = -other.offset;
      if (std::none_of(corners.begin(), corners.end(),
                       [&](const Vector3d& p) { return over_patch(plane, p); }))
        continue;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const Vector3d& p : corners) {
        lo = std::min(lo, plane.normal_W.dot(p));
        hi = std::max(hi, plane.normal_W.dot(p));
      }
      worst = std::max(worst, std::min(hi, plane.offset) - std::max(lo, back));
      continue;
    }
    for (const Vector3d& p : corners)
      if (over_patch(plane, p)) worst = std::max(worst, plane.offset - plane.normal_W.dot(p));
  }
  return worst;
}

logs::Status generate_grasps(const ObjectPrimitive& object,
                             std::span<const EnvironmentPlane> planes,
                             const PickPlaceOptions& options, std::vector<Grasp>& out) {
  out.clear();
  PIVOT_RETURN_IF_ERROR(check_object(object));
  PIVOT_RETURN_IF_ERROR(check_options(options));
  EnvironmentAxes axes;
  PIVOT_RETURN_IF_ERROR(environment_axes(planes, axes));
  std::vector<Grasp> all;
  if (object.type == PrimitiveType::kCuboid) {
    cuboid_grasps(object, options, all);
  } else {
    cylinder_grasps(object, options, all);
  }
  for (const Grasp& g : all) {
    const Isometry3d X_WG = object.X_WO * g.X_OG;
    if (!approach_allowed(X_WG.linear().col(2), axes, options)) continue;
    if (!hand_clear(X_WG, g.X_OG, g.width, object, planes, options)) continue;
    out.push_back(g);
  }
  return logs::Status::ok();
}

logs::Status generate_placements(const ObjectPrimitive& object,
                                 std::span<const EnvironmentPlane> planes,
                                 const PickPlaceOptions& options,
                                 std::vector<Eigen::Isometry3d>& out) {
  out.clear();
  PIVOT_RETURN_IF_ERROR(check_object(object));
  PIVOT_RETURN_IF_ERROR(check_options(options));
  EnvironmentAxes axes;
  PIVOT_RETURN_IF_ERROR(environment_axes(planes, axes));
  const EnvironmentPlane& floor = *find_floor(planes);  // environment_axes found one
  for (const Matrix3d& stable : stable_orientations(object, axes)) {
    const bool standing_cylinder =
        object.type == PrimitiveType::kCylinder && std::abs(stable.col(2).dot(axes.z_W)) > 0.5;
    for (double theta : options.planar_rotations) {
      // A standing cylinder turned about its axis is the same placement.
      if (standing_cylinder && theta != options.planar_rotations.front()) continue;
      const Matrix3d R = Eigen::AngleAxisd(theta, axes.z_W).toRotationMatrix() * stable;
      const double hz = half_extent(object, R, axes.z_W);
      const double range_u =
          floor.half_size.x() - half_extent(object, R, floor.axis_u_W) - options.placement_margin;
      const double range_v =
          floor.half_size.y() - half_extent(object, R, floor.axis_v_W) - options.placement_margin;
      for (double u : grid(range_u, options.grid_spacing)) {
        for (double v : grid(range_v, options.grid_spacing)) {
          Isometry3d X_WO = Isometry3d::Identity();
          X_WO.linear() = R;
          const Vector3d p_floor = floor.centre_W + u * floor.axis_u_W + v * floor.axis_v_W;
          // On the floor plane (its centre may sit off the plane by the fit), then lifted.
          X_WO.translation() = p_floor +
                               (floor.offset - floor.normal_W.dot(p_floor)) * floor.normal_W +
                               (hz + options.drop_height) * floor.normal_W;
          if (environment_penetration(object, X_WO, planes) > options.intersection_tolerance)
            continue;
          out.push_back(X_WO);
        }
      }
    }
  }
  return logs::Status::ok();
}

logs::Status generate_pick_place_parameters(
    const ObjectPrimitive& object, std::span<const EnvironmentPlane> planes,
    const PickPlaceOptions& options,
    const std::function<bool(const Eigen::Isometry3d& X_WG)>& reachable,
    std::vector<PickPlaceParameter>& out) {
  out.clear();
  std::vector<Grasp> grasps;
  std::vector<Isometry3d> placements;
  PIVOT_RETURN_IF_ERROR(generate_grasps(object, planes, options, grasps));
  PIVOT_RETURN_IF_ERROR(generate_placements(object, planes, options, placements));
  for (const Isometry3d& X : options.extra_placements) {
    if (!X.matrix().allFinite())
      return logs::Status::error("pick-and-place: an extra placement is not finite");
    ObjectPrimitive placed = object;
    placed.X_WO = X;
    if (environment_penetration(placed, X, planes) <= options.intersection_tolerance)
      placements.push_back(X);
  }
  EnvironmentAxes axes;
  PIVOT_RETURN_IF_ERROR(environment_axes(planes, axes));
  const EnvironmentPlane& floor = *find_floor(planes);
  const double top = wall_top(planes, floor);
  std::vector<char> placed_once(placements.size(), 0);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const Grasp& g = grasps[i];
    if (reachable && !reachable(object.X_WO * g.X_OG)) continue;
    for (std::size_t j = 0; j < placements.size(); ++j) {
      if (options.one_grasp_per_placement && placed_once[j]) continue;
      const Isometry3d X_WG = placements[j] * g.X_OG;
      if (!approach_allowed(X_WG.linear().col(2), axes, options)) continue;
      ObjectPrimitive placed = object;
      placed.X_WO = placements[j];
      if (!hand_clear(X_WG, g.X_OG, g.width, placed, planes, options)) continue;
      const Isometry3d X_WG_pick = object.X_WO * g.X_OG;
      if (options.exclude && options.exclude(X_WG_pick, placements[j])) continue;
      const double lift = carry_lift(object, g.X_OG, X_WG_pick, X_WG, axes, floor, top, options);
      if (lift < 0) continue;
      if (reachable && !reachable(X_WG)) continue;
      bool carried = true;
      for (int c = 1; c <= options.carry_checks && reachable && carried; ++c) {
        const double s = static_cast<double>(c) / (options.carry_checks + 1);
        carried = reachable(carry_pose(X_WG_pick, X_WG, s, axes, lift));
      }
      if (!carried) continue;
      PickPlaceParameter p;
      p.X_OG = g.X_OG;
      p.width = g.width;
      p.lift = lift;
      p.X_WO_place = placements[j];
      p.grasp_index = static_cast<int>(i);
      p.placement_index = static_cast<int>(j);
      out.push_back(p);
      placed_once[j] = 1;
    }
  }
  return logs::Status::ok();
}

}  // namespace pivot
