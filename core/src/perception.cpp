// perceive(): input checks, shelf box and planes, object segmentation and clustering, the choice
// between the cuboid and cylinder fits, contact candidates; and the symmetry-aware error helpers.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "perception_internal.hpp"

namespace pivot {
namespace {

using logs::Status;

std::string format(const char* fmt, double a) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// Yaw of the minimum-area rectangle around the footprint (rotating calipers over hull edges).
double footprint_yaw(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector2d> xy(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) xy[i] = points[i].head<2>();
  const std::vector<Eigen::Vector2d> hull = convex_hull(std::move(xy));
  double best_area = INFINITY, best_yaw = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d edge = hull[(i + 1) % hull.size()] - hull[i];
    if (edge.norm() < 1e-9) continue;
    const Eigen::Vector2d u = edge.normalized(), v(-u.y(), u.x());
    double lo_u = INFINITY, hi_u = -INFINITY, lo_v = INFINITY, hi_v = -INFINITY;
    for (const Eigen::Vector2d& q : hull) {
      lo_u = std::min(lo_u, u.dot(q));
      hi_u = std::max(hi_u, u.dot(q));
      lo_v = std::min(lo_v, v.dot(q));
      hi_v = std::max(hi_v, v.dot(q));
    }
    const double area = (hi_u - lo_u) * (hi_v - lo_v);
    if (area < best_area) {
      best_area = area;
      best_yaw = std::atan2(u.y(), u.x());
    }
  }
  return best_yaw;
}

// Least-squares plane through the points (PCA), normal oriented along `toward`.
void fit_plane(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& inliers,
               const Eigen::Vector3d& toward, EnvironmentPlane& plane) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : inliers) mean += points[i];
  mean /= static_cast<double>(inliers.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : inliers) cov.noalias() += (points[i] - mean) * (points[i] - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0).normalized();
  if (n.dot(toward) < 0) n = -n;
  plane.normal_W = n;
  plane.offset = n.dot(mean);
  plane.inlier_count = static_cast<int>(inliers.size());
  // In-plane axes: horizontal u, then v = n × u; the patch from the inliers' extremes.
  Eigen::Vector3d u = std::abs(n.z()) > 0.9 ? Eigen::Vector3d(Eigen::Vector3d::UnitX() - n.x() * n)
                                            : Eigen::Vector3d(n.cross(Eigen::Vector3d::UnitZ()));
  u.normalize();
  plane.axis_u_W = u;
  plane.axis_v_W = n.cross(u);
  double lo_u = INFINITY, hi_u = -INFINITY, lo_v = INFINITY, hi_v = -INFINITY, ss = 0;
  for (int i : inliers) {
    const Eigen::Vector3d d = points[i] - mean;
    lo_u = std::min(lo_u, d.dot(u));
    hi_u = std::max(hi_u, d.dot(u));
    lo_v = std::min(lo_v, d.dot(plane.axis_v_W));
    hi_v = std::max(hi_v, d.dot(plane.axis_v_W));
    ss += d.dot(n) * d.dot(n);
  }
  plane.centre_W = mean + u * 0.5 * (lo_u + hi_u) + plane.axis_v_W * 0.5 * (lo_v + hi_v);
  plane.half_size = Eigen::Vector2d(0.5 * (hi_u - lo_u), 0.5 * (hi_v - lo_v));
  plane.rms_residual = std::sqrt(ss / static_cast<double>(inliers.size()));
}

// Peak of a histogram of values in [0, range): the innermost local maximum holding at least 30 %
// of the largest bin when `innermost`, else the largest bin. Returns false when empty.
bool histogram_peak(const std::vector<double>& values, double range, double bin, bool innermost,
                    double& peak) {
  const int bins = static_cast<int>(std::ceil(range / bin));
  std::vector<int> h(bins, 0);
  for (double v : values)
    if (v >= 0 && v < range) ++h[std::min(bins - 1, static_cast<int>(v / bin))];
  const int max_count = *std::max_element(h.begin(), h.end());
  if (max_count == 0) return false;
  int chosen = static_cast<int>(std::max_element(h.begin(), h.end()) - h.begin());
  if (innermost) {
    for (int b = bins - 1; b >= 0; --b) {
      const bool local = (b == 0 || h[b] >= h[b - 1]) && (b == bins - 1 || h[b] >= h[b + 1]);
      if (local && h[b] >= 0.3 * max_count) {
        chosen = b;
        break;
      }
    }
  }
  peak = (chosen + 0.5) * bin;
  return true;
}

// Scene box axes in W: x_S along the footprint's long side, then (after the walls) y_S inward.
struct SceneBox {
  Eigen::Vector3d x_axis, y_axis;
  double lo_x, hi_x, lo_y, hi_y;
};

SceneBox scene_box(const std::vector<Eigen::Vector3d>& points, double yaw) {
  Eigen::Vector3d e1(std::cos(yaw), std::sin(yaw), 0), e2(-std::sin(yaw), std::cos(yaw), 0);
  SceneBox box{e1, e2, INFINITY, -INFINITY, INFINITY, -INFINITY};
  for (const Eigen::Vector3d& p : points) {
    box.lo_x = std::min(box.lo_x, e1.dot(p));
    box.hi_x = std::max(box.hi_x, e1.dot(p));
    box.lo_y = std::min(box.lo_y, e2.dot(p));
    box.hi_y = std::max(box.hi_y, e2.dot(p));
  }
  if (box.hi_y - box.lo_y > box.hi_x - box.lo_x) {
    box = SceneBox{e2, -e1, box.lo_y, box.hi_y, -box.hi_x, -box.lo_x};
  }
  return box;
}

// Wall candidate on the side of the box whose outward direction is `out` with boundary at
// `boundary` (= max of out · p): the innermost dense face within max_wall_thickness.
bool find_wall(const std::vector<Eigen::Vector3d>& points, const std::vector<char>& above_floor,
               const Eigen::Vector3d& out, double boundary, const PerceptionOptions& options,
               EnvironmentPlane& wall) {
  std::vector<double> depth;
  depth.reserve(points.size() / 4);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i]) depth.push_back(boundary - out.dot(points[i]));
  double peak = 0;
  if (!histogram_peak(depth, options.max_wall_thickness, 0.002, true, peak)) return false;
  std::vector<int> inliers;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i] && std::abs(boundary - out.dot(points[i]) - peak) < 0.004)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, -out, wall);
  // Re-collect inliers on the refined plane, refit once.
  const double band =
      std::clamp(3 * wall.rms_residual, options.wall_threshold_min, options.wall_threshold_max);
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i] && std::abs(wall.normal_W.dot(points[i]) - wall.offset) < band)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, -out, wall);
  return true;
}

Status check_input(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                   std::vector<Eigen::Vector3d>& points, std::vector<int>& index,
                   PerceptionDiagnostics& diag) {
  diag.input_points = static_cast<int>(points_W.size());
  if (points_W.empty()) return Status::error("empty cloud: no points to perceive");
  points.reserve(points_W.size());
  index.reserve(points_W.size());
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    if (!points_W[i].allFinite()) {
      ++diag.dropped_non_finite;
      continue;
    }
    points.push_back(points_W[i].cast<double>());
    index.push_back(static_cast<int>(i));
  }
  if (diag.dropped_non_finite > 0)
    diag.warnings.push_back(std::to_string(diag.dropped_non_finite) + " non-finite points dropped");
  if (static_cast<int>(points.size()) < options.min_points)
    return Status::error("cloud has " + std::to_string(points.size()) + " finite points (" +
                         std::to_string(diag.dropped_non_finite) +
                         " non-finite dropped): need at least " +
                         std::to_string(options.min_points));
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent = (hi - lo).maxCoeff();
  if (extent > options.max_extent)
    return Status::error(format("cloud spans %.0f m: is it in millimetres?", extent));
  return Status::ok();
}

// Clusters the candidate points by voxel connectivity (26-neighbourhood); labels[i] = cluster id,
// clusters sorted by size, largest first.
std::vector<std::vector<int>> cluster_points(const std::vector<Eigen::Vector3d>& points,
                                             double cell) {
  internal::VoxelGrid grid;
  grid.build(points, cell);
  // Union-find over occupied voxels, indexed by their position in `order` ranges.
  std::vector<std::pair<std::uint64_t, std::pair<int, int>>> voxels(grid.ranges().begin(),
                                                                    grid.ranges().end());
  std::unordered_map<std::uint64_t, int> voxel_id;
  voxel_id.reserve(voxels.size());
  for (std::size_t v = 0; v < voxels.size(); ++v)
    voxel_id.emplace(voxels[v].first, static_cast<int>(v));
  std::vector<int> parent(voxels.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    const Eigen::Vector3i c = grid.cell_of(points[grid.order()[voxels[v].second.first]]);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it =
              voxel_id.find(internal::VoxelGrid::key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it != voxel_id.end()) parent[find(static_cast<int>(v))] = find(it->second);
        }
  }
  std::unordered_map<int, int> root_cluster;
  std::vector<std::vector<int>> clusters;
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    const int root = find(static_cast<int>(v));
    auto [it, inserted] = root_cluster.emplace(root, static_cast<int>(clusters.size()));
    if (inserted) clusters.emplace_back();
    for (int k = voxels[v].second.first; k < voxels[v].second.second; ++k)
      clusters[it->second].push_back(grid.order()[k]);
  }
  std::sort(clusters.begin(), clusters.end(),
            [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

// Grid samples on the primitive's surface, spacing about `spacing`.
void surface_samples(const ObjectPrimitive& object, double spacing,
                     std::vector<Eigen::Vector3d>& samples) {
  const Eigen::Vector3d h = 0.5 * object.dimensions;
  const auto steps = [&](double length) {
    return std::max(1, static_cast<int>(std::ceil(length / spacing)));
  };
  if (object.type == PrimitiveType::kCuboid) {
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const int na = steps(2 * h(a)), nb = steps(2 * h(b));
      for (int side = -1; side <= 1; side += 2)
        for (int i = 0; i <= na; ++i)
          for (int j = 0; j <= nb; ++j) {
            Eigen::Vector3d p;
            p(axis) = side * h(axis);
            p(a) = -h(a) + 2 * h(a) * i / na;
            p(b) = -h(b) + 2 * h(b) * j / nb;
            samples.push_back(object.X_WO * p);
          }
    }
    return;
  }
  const double r = h.x();
  const int n_theta = steps(2 * M_PI * r), n_z = steps(2 * h.z());
  for (int i = 0; i < n_theta; ++i) {
    const double t = 2 * M_PI * i / n_theta;
    for (int j = 0; j <= n_z; ++j)
      samples.push_back(object.X_WO * Eigen::Vector3d(r * std::cos(t), r * std::sin(t),
                                                      -h.z() + 2 * h.z() * j / n_z));
    for (int ring = 1; ring * spacing < r; ++ring)
      for (int side = -1; side <= 1; side += 2) {
        const double rr = r - ring * spacing;
        samples.push_back(object.X_WO *
                          Eigen::Vector3d(rr * std::cos(t), rr * std::sin(t), side * h.z()));
      }
  }
  samples.push_back(object.X_WO * Eigen::Vector3d(0, 0, h.z()));
  samples.push_back(object.X_WO * Eigen::Vector3d(0, 0, -h.z()));
}

void contact_candidates(const PerceptionOptions& options, PerceptionResult& result) {
  std::vector<Eigen::Vector3d> samples;
  surface_samples(result.object, options.contact_spacing, samples);
  constexpr double kPatchMargin = 0.02;
  for (const Eigen::Vector3d& p : samples)
    for (std::size_t k = 0; k < result.planes.size(); ++k) {
      const EnvironmentPlane& plane = result.planes[k];
      const double distance = plane.normal_W.dot(p) - plane.offset;
      if (std::abs(distance) > options.contact_candidate_distance) continue;
      const Eigen::Vector3d d = p - plane.centre_W;
      if (std::abs(d.dot(plane.axis_u_W)) > plane.half_size(0) + kPatchMargin ||
          std::abs(d.dot(plane.axis_v_W)) > plane.half_size(1) + kPatchMargin)
        continue;
      result.contacts.push_back(ContactCandidate{p, static_cast<int>(k), distance,
                                                 std::abs(distance) <= options.contact_distance});
    }
}

}  // namespace

logs::Status perceive(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                      PerceptionResult& result) {
  result = PerceptionResult{};
  PerceptionDiagnostics& diag = result.diagnostics;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> index;
  PIVOT_RETURN_IF_ERROR(check_input(points_W, options, points, index, diag));
  const std::size_t n = points.size();

  // Scene box: yaw from the footprint, x along the long side.
  diag.shelf_yaw = footprint_yaw(points);
  SceneBox box = scene_box(points, diag.shelf_yaw);
  double z_lo = INFINITY;
  for (const Eigen::Vector3d& p : points) z_lo = std::min(z_lo, p.z());

  // Floor: the densest horizontal layer near the bottom, refined by least squares.
  std::vector<double> heights(n);
  for (std::size_t i = 0; i < n; ++i) heights[i] = points[i].z() - z_lo;
  double floor_peak = 0;
  if (!histogram_peak(heights, 0.06, 0.002, false, floor_peak))
    return Status::error("no floor found: no points near the bottom of the cloud");
  std::vector<int> floor_inliers;
  for (std::size_t i = 0; i < n; ++i)
    if (std::abs(heights[i] - floor_peak) < 0.004) floor_inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(floor_inliers.size()) < options.min_plane_points)
    return Status::error("no floor found: " + std::to_string(floor_inliers.size()) +
                         " points on the densest horizontal layer");
  EnvironmentPlane floor;
  floor.role = PlaneRole::kFloor;
  fit_plane(points, floor_inliers, Eigen::Vector3d::UnitZ(), floor);
  std::vector<char> environment(n, 0), above_floor(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double h = floor.normal_W.dot(points[i]) - floor.offset;
    environment[i] = h < options.floor_threshold;
    above_floor[i] = !environment[i];
  }

  // Walls on the four sides of the box; the back wall decides which way y_S points.
  std::array<EnvironmentPlane, 4> walls;
  std::array<bool, 4> found{};
  const std::array<Eigen::Vector3d, 4> outward = {-box.x_axis, box.x_axis, -box.y_axis, box.y_axis};
  const std::array<double, 4> boundary = {-box.lo_x, box.hi_x, -box.lo_y, box.hi_y};
  for (int s = 0; s < 4; ++s)
    found[s] = find_wall(points, above_floor, outward[s], boundary[s], options, walls[s]);
  Eigen::Vector3d centre_W = floor.centre_W;
  const bool back_is_plus =
      found[3] != found[2] ? found[3] : box.y_axis.dot(centre_W - options.p_W_front) > 0;
  const int back = back_is_plus ? 3 : 2, front = back_is_plus ? 2 : 3;
  // x_S = y_S × z: the left wall is on −x_S.
  const int left = back_is_plus ? 0 : 1, right = back_is_plus ? 1 : 0;
  if (!back_is_plus) box.y_axis = -box.y_axis;
  if (!back_is_plus) box.x_axis = -box.x_axis;
  diag.shelf_yaw = std::atan2(box.x_axis.y(), box.x_axis.x());
  found[front] = false;
  walls[left].role = PlaneRole::kLeftWall;
  walls[right].role = PlaneRole::kRightWall;
  walls[back].role = PlaneRole::kBackWall;
  result.planes.push_back(floor);
  for (int s : {left, right, back}) {
    if (!found[s]) continue;
    result.planes.push_back(walls[s]);
    const double band = std::clamp(3 * walls[s].rms_residual, options.wall_threshold_min,
                                   options.wall_threshold_max);
    for (std::size_t i = 0; i < n; ++i)
      if (walls[s].normal_W.dot(points[i]) - walls[s].offset < band) environment[i] = 1;
  }

  // Object: what is left, clustered by connectivity.
  std::vector<Eigen::Vector3d> candidates;
  std::vector<int> candidate_index;
  for (std::size_t i = 0; i < n; ++i) {
    if (environment[i]) {
      result.environment_indices.push_back(index[i]);
    } else {
      candidates.push_back(points[i]);
      candidate_index.push_back(static_cast<int>(i));
    }
  }
  if (candidates.empty()) return Status::error("no object found: all points are on the shelf");
  const std::vector<std::vector<int>> clusters =
      cluster_points(candidates, options.cluster_distance);
  for (const auto& c : clusters) {
    diag.cluster_sizes.push_back(static_cast<int>(c.size()));
    if (static_cast<int>(c.size()) >= options.min_object_points) ++diag.object_clusters;
  }
  if (diag.object_clusters == 0)
    return Status::error("no object found: all points are on the shelf (" +
                         std::to_string(candidates.size()) + " stray points ignored)");
  if (diag.object_clusters > 1) {
    const std::string sizes = std::to_string(clusters[0].size()) + " and " +
                              std::to_string(clusters[1].size()) + " points";
    if (!options.allow_multiple_objects)
      return Status::error(std::to_string(diag.object_clusters) + " objects found (" + sizes +
                           "): perception handles one object per scene");
    diag.warnings.push_back(std::to_string(diag.object_clusters) + " objects found (" + sizes +
                            "): kept the largest");
  }
  std::vector<Eigen::Vector3d> object_points;
  object_points.reserve(clusters[0].size());
  for (int c : clusters[0]) {
    object_points.push_back(candidates[c]);
    result.object_indices.push_back(index[candidate_index[c]]);
  }
  for (std::size_t k = 1; k < clusters.size(); ++k)
    for (int c : clusters[k]) result.environment_indices.push_back(index[candidate_index[c]]);

  // Both fits; the smaller mean surface distance wins.
  std::vector<Eigen::Vector3d> normals;
  std::vector<char> valid;
  internal::estimate_normals(object_points, options.normal_radius, normals, valid);
  diag.points_with_normals = static_cast<int>(std::count(valid.begin(), valid.end(), 1));
  const internal::FloorConstraint floor_constraint{floor.normal_W, floor.offset};
  if (!internal::fit_cuboid(object_points, normals, valid, floor_constraint,
                            options.normal_cluster_angle, result.cuboid_fit))
    return Status::error("object has no planar patches to fit (" +
                         std::to_string(object_points.size()) + " points)");
  internal::fit_cylinder(object_points, normals, valid, floor_constraint, result.cuboid_fit,
                         result.cylinder_fit);
  diag.cuboid_residual = internal::surface_residual(object_points, result.cuboid_fit);
  diag.cylinder_residual = internal::surface_residual(object_points, result.cylinder_fit);
  const bool cuboid = diag.cuboid_residual <= diag.cylinder_residual;
  result.object = cuboid ? result.cuboid_fit : result.cylinder_fit;
  const double best = std::min(diag.cuboid_residual, diag.cylinder_residual);
  const double other = std::max(diag.cuboid_residual, diag.cylinder_residual);
  result.object.confidence = other > 0 ? 1.0 - best / other : 0.0;

  contact_candidates(options, result);
  return Status::ok();
}

double cuboid_rotation_error(const Eigen::Matrix3d& R_WA, const Eigen::Matrix3d& R_WB) {
  const Eigen::Matrix3d R_AB = R_WA.transpose() * R_WB;
  double best = INFINITY;
  const std::array<std::array<int, 3>, 6> perms = {
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  for (const auto& perm : perms)
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
      for (int j = 0; j < 3; ++j) P(perm[j], j) = (signs >> j) & 1 ? -1.0 : 1.0;
      if (P.determinant() < 0) continue;
      // trace(R_ABᵀ P) = 1 + 2 cos θ of the residual rotation.
      const double c = std::clamp(0.5 * ((R_AB.transpose() * P).trace() - 1.0), -1.0, 1.0);
      best = std::min(best, std::acos(c));
    }
  return best;
}

double cylinder_axis_error(const Eigen::Matrix3d& R_WA, const Eigen::Matrix3d& R_WB) {
  return std::acos(std::clamp(std::abs(R_WA.col(2).dot(R_WB.col(2))), 0.0, 1.0));
}

PrimitiveError compare_primitives(const ObjectPrimitive& estimate, const ObjectPrimitive& truth) {
  PrimitiveError e;
  e.type_matches = estimate.type == truth.type;
  e.position_error = (estimate.X_WO.translation() - truth.X_WO.translation()).norm();
  if (!e.type_matches) return e;
  const Eigen::Matrix3d R_E = estimate.X_WO.linear(), R_T = truth.X_WO.linear();
  if (truth.type == PrimitiveType::kCylinder) {
    e.rotation_error = cylinder_axis_error(R_E, R_T);
    e.dimension_error = estimate.dimensions - truth.dimensions;
  } else {
    e.rotation_error = cuboid_rotation_error(R_E, R_T);
    // Pair each truth axis with the estimate axis most parallel to it.
    const Eigen::Matrix3d C = (R_E.transpose() * R_T).cwiseAbs();
    for (int j = 0; j < 3; ++j) {
      Eigen::Index i = 0;
      C.col(j).maxCoeff(&i);
      e.dimension_error(j) = estimate.dimensions(i) - truth.dimensions(j);
    }
  }
  e.max_dimension_error = e.dimension_error.cwiseAbs().maxCoeff();
  return e;
}

}  // namespace pivot
