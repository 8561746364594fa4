// perceive(): input checks, shelf box and planes, object segmentation and clustering, the choice
// between the cuboid and cylinder fits, contact candidates; and the symmetry-aware error helpers.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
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

using internal::PerceptionScratch;

// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise; sorts p.
void convex_hull(std::vector<Eigen::Vector2d>& p, std::vector<Eigen::Vector2d>& hull) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) {
    hull.assign(p.begin(), p.end());
    return;
  }
  hull.resize(2 * p.size());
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
}

// Yaw of the minimum-area rectangle around the footprint (rotating calipers over hull edges).
double footprint_yaw(const std::vector<Eigen::Vector3d>& points, PerceptionScratch& ws) {
  std::vector<Eigen::Vector2d>& xy = ws.xy;
  xy.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) xy[i] = points[i].head<2>();
  const std::vector<Eigen::Vector2d>& hull = ws.hull;
  convex_hull(xy, ws.hull);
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
                    std::vector<int>& h, double& peak) {
  const int bins = static_cast<int>(std::ceil(range / bin));
  h.assign(bins, 0);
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

// Fraction of the 2 cm bins of [lo, hi] along the unit axis `along` that hold inliers.
double coverage(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& inliers,
                const Eigen::Vector3d& along, double lo, double hi, std::vector<char>& hit) {
  constexpr double kBin = 0.02;
  const int bins = std::max(1, static_cast<int>(std::ceil((hi - lo) / kBin)));
  hit.assign(bins, 0);
  for (int i : inliers) {
    const int b = static_cast<int>(std::floor((along.dot(points[i]) - lo) / kBin));
    if (b >= 0 && b < bins) hit[b] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / bins;
}

// The wall face at `peak` (depth from the boundary): points within 4 mm, refitted once on the
// plane; false unless it faces into the box and spans the side.
bool fit_wall_at(double peak, const std::vector<Eigen::Vector3d>& points,
                 const std::vector<char>& above_floor, const Eigen::Vector3d& out, double boundary,
                 const Eigen::Vector3d& along, double along_lo, double along_hi,
                 const PerceptionOptions& options, PerceptionScratch& ws, EnvironmentPlane& wall) {
  std::vector<int>& inliers = ws.inliers;
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i] && std::abs(boundary - out.dot(points[i]) - peak) < 0.004)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, -out, wall);
  const double band =
      std::clamp(3 * wall.rms_residual, options.wall_threshold_min, options.wall_threshold_max);
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i] && std::abs(wall.normal_W.dot(points[i]) - wall.offset) < band)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, -out, wall);
  // A strip of a neighbouring wall (a missing side wall) tilts away; the end faces of side walls
  // (a missing back wall) or a tall object's face leave much of the side empty.
  if (wall.normal_W.dot(-out) < std::cos(options.max_wall_tilt)) return false;
  return coverage(points, inliers, along, along_lo, along_hi, ws.hit) >= options.min_wall_coverage;
}

// Wall candidate on the side of the box whose outward direction is `out` with boundary at
// `boundary` (= max of out · p): the innermost dense face within max_wall_thickness.
// `along` spans the box side over [along_lo, along_hi].
bool find_wall(const std::vector<Eigen::Vector3d>& points, const std::vector<char>& above_floor,
               const Eigen::Vector3d& out, double boundary, const Eigen::Vector3d& along,
               double along_lo, double along_hi, const PerceptionOptions& options,
               PerceptionScratch& ws, EnvironmentPlane& wall) {
  constexpr double kBin = 0.002;
  const int bins = static_cast<int>(std::ceil(options.max_wall_thickness / kBin));
  std::vector<int>& count = ws.counts;
  count.assign(bins, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = boundary - out.dot(points[i]);
    if (above_floor[i] && d >= 0 && d < options.max_wall_thickness)
      ++count[std::min(bins - 1, static_cast<int>(d / kBin))];
  }
  const int max_count = *std::max_element(count.begin(), count.end());
  // Dense faces innermost first: the first that is a wall wins, so that a tall object's face in
  // front of the wall (covering only part of the side) is passed over.
  for (int b = bins - 1; b >= 0; --b) {
    const bool local =
        (b == 0 || count[b] >= count[b - 1]) && (b == bins - 1 || count[b] >= count[b + 1]);
    if (!local || count[b] == 0 || count[b] < 0.3 * max_count) continue;
    if (fit_wall_at((b + 0.5) * kBin, points, above_floor, out, boundary, along, along_lo, along_hi,
                    options, ws, wall))
      return true;
  }
  return false;
}

// Median of the values (reordered).
double median(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// One face of a divider near x_S = face, normal `toward` (into the free side): the points within
// 4 mm, refitted once on the plane like a wall; false unless it is upright and spans the depth
// [y_front, y_back] along `along`.
bool fit_divider_face(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& x,
                      const std::vector<double>& h, const std::vector<char>& environment,
                      double face, const Eigen::Vector3d& toward, const Eigen::Vector3d& along,
                      double y_front, double y_back, const PerceptionOptions& options,
                      PerceptionScratch& ws, EnvironmentPlane& plane) {
  constexpr double kFaceBand = 0.004;
  std::vector<int>& inliers = ws.inliers;
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!environment[i] && h[i] > options.floor_threshold && std::abs(x[i] - face) < kFaceBand)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, toward, plane);
  const double band =
      std::clamp(3 * plane.rms_residual, options.wall_threshold_min, options.wall_threshold_max);
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!environment[i] && h[i] > options.floor_threshold &&
        std::abs(plane.normal_W.dot(points[i]) - plane.offset) < band)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, toward, plane);
  plane.role = PlaneRole::kMiddleWall;
  return plane.normal_W.dot(toward) >= std::cos(options.max_wall_tilt) &&
         coverage(points, inliers, along, y_front, y_back, ws.hit) >= options.min_wall_coverage;
}

// Internal divider: a thin slab across the shelf (normal along x_S) from the floor's front edge to
// the back. Objects stand at least kObjectSetBack behind that edge, so the points above the floor
// in front of it are the divider's front strip; they locate its two side faces, each of which is
// then fitted like a wall. The slab between the faces becomes environment, reported as two
// kMiddleWall planes.
void find_divider(const std::vector<Eigen::Vector3d>& points, const EnvironmentPlane& floor,
                  const SceneBox& box, const PerceptionOptions& options, PerceptionScratch& ws,
                  std::vector<char>& environment, std::vector<EnvironmentPlane>& planes) {
  constexpr double kObjectSetBack = 0.008, kFaceBand = 0.004;
  const std::size_t n = points.size();
  std::vector<double>&x = ws.x, &y = ws.y, &h = ws.h, &floor_y = ws.floor_y;
  x.resize(n);
  y.resize(n);
  h.resize(n);
  floor_y.clear();
  double top = 0;  // highest candidate point above the floor
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = box.x_axis.dot(points[i]);
    y[i] = box.y_axis.dot(points[i]);
    h[i] = floor.normal_W.dot(points[i]) - floor.offset;
    if (std::abs(h[i]) < kFaceBand) floor_y.push_back(y[i]);
    if (!environment[i]) top = std::max(top, h[i]);
  }
  if (floor_y.size() < 100) return;
  // Floor's front and back edges (robust to strays).
  const std::size_t k = floor_y.size() / 100;
  std::nth_element(floor_y.begin(), floor_y.begin() + k, floor_y.end());
  const double y_front = floor_y[k];
  std::nth_element(floor_y.begin(), floor_y.end() - 1 - k, floor_y.end());
  const double y_back = *(floor_y.end() - 1 - k);
  std::vector<double>& strip_x = ws.strip_x;
  strip_x.clear();
  double strip_lo = INFINITY, strip_hi = -INFINITY;
  for (std::size_t i = 0; i < n; ++i)
    if (!environment[i] && h[i] > options.floor_threshold && y[i] < y_front + kObjectSetBack) {
      strip_x.push_back(x[i]);
      strip_lo = std::min(strip_lo, h[i]);
      strip_hi = std::max(strip_hi, h[i]);
    }
  if (static_cast<int>(strip_x.size()) < options.min_object_points ||
      strip_hi - strip_lo < 0.5 * top)
    return;
  const double mid = median(strip_x);
  // Strays off the slab (wall edges) are dropped: the divider is at most max_wall_thickness thick.
  std::erase_if(strip_x, [&](double v) { return std::abs(v - mid) > options.max_wall_thickness; });
  if (static_cast<int>(strip_x.size()) < options.min_object_points) return;
  std::array<EnvironmentPlane, 2> faces;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;
    // The face: the median of the strip's outermost points on this side.
    double edge = 0;
    for (double v : strip_x) edge = std::max(edge, sign * (v - mid));
    std::vector<double>& outer = ws.outer;
    outer.clear();
    for (double v : strip_x)
      if (sign * (v - mid) > edge - kFaceBand) outer.push_back(v);
    const double face = median(outer);
    if (!fit_divider_face(points, x, h, environment, face, sign * box.x_axis, box.y_axis, y_front,
                          y_back, options, ws, faces[side]))
      return;
  }
  // The slab: behind both faces.
  std::array<double, 2> band;
  for (int side = 0; side < 2; ++side)
    band[side] = std::clamp(3 * faces[side].rms_residual, options.wall_threshold_min,
                            options.wall_threshold_max);
  for (std::size_t i = 0; i < n; ++i)
    if (faces[0].normal_W.dot(points[i]) - faces[0].offset < band[0] &&
        faces[1].normal_W.dot(points[i]) - faces[1].offset < band[1])
      environment[i] = 1;
  planes.push_back(faces[0]);
  planes.push_back(faces[1]);
}

Status check_input(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                   std::vector<Eigen::Vector3d>& points, std::vector<int>& index,
                   PerceptionDiagnostics& diag) {
  diag.input_points = static_cast<int>(points_W.size());
  if (points_W.empty()) return Status::error("empty cloud: no points to perceive");
  points.clear();
  index.clear();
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

// Clusters the candidate points by voxel connectivity (26-neighbourhood): ws.point_cluster[i] is
// candidate i's cluster, ws.cluster_size the sizes, ws.cluster_order the clusters largest first.
void cluster_points(const std::vector<Eigen::Vector3d>& points, double cell,
                    PerceptionScratch& ws) {
  internal::VoxelGrid& grid = ws.cluster_grid;
  grid.build(points, cell);
  // Union-find over occupied voxels.
  const std::vector<internal::Voxel>& voxels = grid.voxels();
  std::vector<int>& parent = ws.parent;
  parent.resize(voxels.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    const Eigen::Vector3i c = grid.cell_of(points[grid.order()[voxels[v].begin]]);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int other = grid.voxel_index(c.x() + dx, c.y() + dy, c.z() + dz);
          if (other >= 0) parent[find(static_cast<int>(v))] = find(other);
        }
  }
  // Cluster ids in order of first voxel; sizes; order by size (ties by id, deterministic).
  ws.root_cluster.assign(voxels.size(), -1);
  ws.cluster_size.clear();
  ws.point_cluster.resize(points.size());
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    int& id = ws.root_cluster[find(static_cast<int>(v))];
    if (id < 0) {
      id = static_cast<int>(ws.cluster_size.size());
      ws.cluster_size.push_back(0);
    }
    ws.cluster_size[id] += voxels[v].end - voxels[v].begin;
    for (int k = voxels[v].begin; k < voxels[v].end; ++k) ws.point_cluster[grid.order()[k]] = id;
  }
  ws.cluster_order.resize(ws.cluster_size.size());
  std::iota(ws.cluster_order.begin(), ws.cluster_order.end(), 0);
  std::sort(ws.cluster_order.begin(), ws.cluster_order.end(), [&](int a, int b) {
    return ws.cluster_size[a] != ws.cluster_size[b] ? ws.cluster_size[a] > ws.cluster_size[b]
                                                    : a < b;
  });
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

void contact_candidates(const PerceptionOptions& options, PerceptionScratch& ws,
                        PerceptionResult& result) {
  std::vector<Eigen::Vector3d>& samples = ws.samples;
  samples.clear();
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

// Empties the result, keeping its vectors' capacity.
void clear_result(PerceptionResult& r) {
  r.object = r.cuboid_fit = r.cylinder_fit = ObjectPrimitive{};
  r.planes.clear();
  r.object_indices.clear();
  r.environment_indices.clear();
  r.contacts.clear();
  PerceptionDiagnostics& d = r.diagnostics;
  d.cluster_sizes.clear();
  d.warnings.clear();
  d.input_points = d.dropped_non_finite = d.object_clusters = d.points_with_normals = 0;
  d.shelf_yaw = d.cuboid_residual = d.cylinder_residual = 0.0;
}

}  // namespace

PerceptionWorkspace::PerceptionWorkspace()
    : scratch_(std::make_unique<internal::PerceptionScratch>()) {}
PerceptionWorkspace::~PerceptionWorkspace() = default;
PerceptionWorkspace::PerceptionWorkspace(PerceptionWorkspace&&) noexcept = default;
PerceptionWorkspace& PerceptionWorkspace::operator=(PerceptionWorkspace&&) noexcept = default;

logs::Status perceive(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                      PerceptionResult& result) {
  PerceptionWorkspace workspace;
  return perceive(points_W, options, workspace, result);
}

logs::Status perceive(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                      PerceptionWorkspace& workspace, PerceptionResult& result) {
  clear_result(result);
  PerceptionScratch& ws = workspace.scratch();
  PerceptionDiagnostics& diag = result.diagnostics;
  std::vector<Eigen::Vector3d>& points = ws.points;
  std::vector<int>& index = ws.index;
  PIVOT_RETURN_IF_ERROR(check_input(points_W, options, points, index, diag));
  const std::size_t n = points.size();

  // Scene box: yaw from the footprint, x along the long side.
  diag.shelf_yaw = footprint_yaw(points, ws);
  SceneBox box = scene_box(points, diag.shelf_yaw);
  double z_lo = INFINITY;
  for (const Eigen::Vector3d& p : points) z_lo = std::min(z_lo, p.z());

  // Floor: the densest horizontal layer near the bottom, refined by least squares.
  std::vector<double>& heights = ws.heights;
  heights.resize(n);
  for (std::size_t i = 0; i < n; ++i) heights[i] = points[i].z() - z_lo;
  double floor_peak = 0;
  if (!histogram_peak(heights, 0.06, 0.002, false, ws.histogram, floor_peak))
    return Status::error("no floor found: no points near the bottom of the cloud");
  std::vector<int>& floor_inliers = ws.inliers;
  floor_inliers.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (std::abs(heights[i] - floor_peak) < 0.004) floor_inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(floor_inliers.size()) < options.min_plane_points)
    return Status::error("no floor found: " + std::to_string(floor_inliers.size()) +
                         " points on the densest horizontal layer");
  EnvironmentPlane floor;
  floor.role = PlaneRole::kFloor;
  fit_plane(points, floor_inliers, Eigen::Vector3d::UnitZ(), floor);
  // The floor band: 3 × the fit's rms, so that low objects stay above it; at most floor_threshold.
  const double floor_band =
      std::clamp(3 * floor.rms_residual, options.wall_threshold_min, options.floor_threshold);
  std::vector<char>&environment = ws.environment, &above_floor = ws.above_floor;
  environment.assign(n, 0);
  above_floor.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double h = floor.normal_W.dot(points[i]) - floor.offset;
    environment[i] = h < floor_band;
    above_floor[i] = !environment[i];
  }

  // Walls on the four sides of the box; the back wall decides which way y_S points.
  std::array<EnvironmentPlane, 4> walls;
  std::array<bool, 4> found{};
  const std::array<Eigen::Vector3d, 4> outward = {-box.x_axis, box.x_axis, -box.y_axis, box.y_axis};
  const std::array<double, 4> boundary = {-box.lo_x, box.hi_x, -box.lo_y, box.hi_y};
  for (int s = 0; s < 4; ++s) {
    const bool side = s < 2;  // walls on ±x_S run along y_S
    found[s] =
        find_wall(points, above_floor, outward[s], boundary[s], side ? box.y_axis : box.x_axis,
                  side ? box.lo_y : box.lo_x, side ? box.hi_y : box.hi_x, options, ws, walls[s]);
  }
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

  find_divider(points, floor, box, options, ws, environment, result.planes);

  // Object: what is left, clustered by connectivity.
  std::vector<Eigen::Vector3d>& candidates = ws.candidates;
  std::vector<int>& candidate_index = ws.candidate_index;
  candidates.clear();
  candidate_index.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (environment[i]) {
      result.environment_indices.push_back(index[i]);
    } else {
      candidates.push_back(points[i]);
      candidate_index.push_back(static_cast<int>(i));
    }
  }
  if (candidates.empty()) return Status::error("no object found: all points are on the shelf");
  cluster_points(candidates, options.cluster_distance, ws);
  for (int c : ws.cluster_order) {
    diag.cluster_sizes.push_back(ws.cluster_size[c]);
    if (ws.cluster_size[c] >= options.min_object_points) ++diag.object_clusters;
  }
  if (diag.object_clusters == 0)
    return Status::error("no object found: all points are on the shelf (" +
                         std::to_string(candidates.size()) + " stray points ignored)");
  if (diag.object_clusters > 1) {
    const std::string sizes = std::to_string(diag.cluster_sizes[0]) + " and " +
                              std::to_string(diag.cluster_sizes[1]) + " points";
    if (!options.allow_multiple_objects && !options.merge_object_clusters)
      return Status::error(std::to_string(diag.object_clusters) + " objects found (" + sizes +
                           "): perception handles one object per scene");
    diag.warnings.push_back(std::to_string(diag.object_clusters) + " clusters (" + sizes +
                            (options.merge_object_clusters ? "): merged into the one object"
                                                           : "): kept the largest"));
  }
  std::vector<Eigen::Vector3d>& object_points = ws.object_points;
  object_points.clear();
  const int object_cluster = ws.cluster_order[0];
  const auto is_object = [&](int cluster) {
    return cluster == object_cluster ||
           (options.merge_object_clusters && ws.cluster_size[cluster] >= options.min_object_points);
  };
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (is_object(ws.point_cluster[c])) {
      object_points.push_back(candidates[c]);
      result.object_indices.push_back(index[candidate_index[c]]);
    } else {
      result.environment_indices.push_back(index[candidate_index[c]]);
    }
  }

  // Both fits; the smaller mean surface distance wins.
  std::vector<Eigen::Vector3d>& normals = ws.normals;
  std::vector<char>& valid = ws.valid;
  internal::estimate_normals(object_points, options.normal_radius, ws.fit, normals, valid);
  diag.points_with_normals = static_cast<int>(std::count(valid.begin(), valid.end(), 1));
  const internal::FloorConstraint floor_constraint{floor.normal_W, floor.offset};
  if (!internal::fit_cuboid(object_points, normals, valid, floor_constraint,
                            options.normal_cluster_angle, ws.fit, result.cuboid_fit))
    return Status::error("object has no planar patches to fit (" +
                         std::to_string(object_points.size()) + " points)");
  internal::fit_cylinder(object_points, normals, valid, floor_constraint, result.cuboid_fit, ws.fit,
                         result.cylinder_fit);
  diag.cuboid_residual = internal::surface_residual(object_points, result.cuboid_fit);
  diag.cylinder_residual = internal::surface_residual(object_points, result.cylinder_fit);
  const bool cuboid = diag.cuboid_residual <= diag.cylinder_residual;
  result.object = cuboid ? result.cuboid_fit : result.cylinder_fit;
  const double best = std::min(diag.cuboid_residual, diag.cylinder_residual);
  const double other = std::max(diag.cuboid_residual, diag.cylinder_residual);
  result.object.confidence = other > 0 ? 1.0 - best / other : 0.0;

  contact_candidates(options, ws, result);
  return Status::ok();
}

Status perceive_depth(std::span<const DepthFrame> frames, const TsdfOptions& fusion,
                      const PerceptionOptions& options, PerceptionWorkspace& workspace,
                      PerceptionResult& result) {
  clear_result(result);
  const Status fused = fuse_depth_frames(frames, fusion, workspace.volume, workspace.fused_points_W,
                                         workspace.fused_normals_W);
  if (!fused.is_ok()) return fused.with_context("fusing depth images");
  return perceive(workspace.fused_points_W, options, workspace, result);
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
