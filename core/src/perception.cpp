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
#include "pivot/depth_filter.hpp"

namespace pivot {
namespace {

using logs::Status;

std::string format(const char* fmt, double a) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

using internal::PerceptionScratch;

// Yaw of the minimum-area rectangle around the footprint (rotating calipers over hull edges).
double footprint_yaw(const std::vector<Eigen::Vector3d>& points, PerceptionScratch& ws) {
  const Eigen::Vector3d u = internal::min_area_side(points, Eigen::Vector3d::UnitZ(), ws.fit);
  return std::atan2(u.y(), u.x());
}

// Least-squares plane through the points (PCA), normal oriented along `toward`.
// `along`, when given, is the direction the patch's first axis u should follow (projected into
// the plane): the shelf's opening for the floor, whose patch is then the board's rectangle and not
// the world-aligned box around a yawed board (L/2 · sin yaw too long at each end).
void fit_plane(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& inliers,
               const Eigen::Vector3d& toward, EnvironmentPlane& plane,
               const Eigen::Vector3d* along = nullptr) {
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
  if (along != nullptr && (*along - along->dot(n) * n).norm() > 0.5) u = *along - along->dot(n) * n;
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

// Robust standard deviation of the points about a plane, from the side behind it: 1.4826 × the
// median of |residual| over the points up to a window behind the plane (those with
// mask[i], when a mask is given). Behind, because an object near the plane lies in front of it
// (its face 3 mm from a wall would widen a two-sided estimate), and the least-squares rms of a
// band's inliers understates the noise: the band cuts the tails off.
double robust_sigma(const std::vector<Eigen::Vector3d>& points, const std::vector<char>* mask,
                    const EnvironmentPlane& plane, const PerceptionOptions& options,
                    PerceptionScratch& ws) {
  std::vector<double>& r = ws.residuals;
  r.clear();
  // The window: 4 × the fit's rms (at least 4 mm), so that what else lies behind (a wall's top
  // edge, the floor board's front face, up to its thickness away) weighs little.
  const double window = std::clamp(4 * plane.rms_residual, 0.004, options.noise_window);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (mask && !(*mask)[i]) continue;
    const double d = plane.offset - plane.normal_W.dot(points[i]);
    if (d >= 0 && d < window) r.push_back(d);
  }
  if (r.size() < 10) return plane.rms_residual;
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return 1.4826 * r[r.size() / 2];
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
  const double band = std::clamp(3 * robust_sigma(points, &above_floor, wall, options, ws),
                                 options.wall_threshold_min, options.wall_threshold_max);
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (above_floor[i] && std::abs(wall.normal_W.dot(points[i]) - wall.offset) < band)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, -out, wall);
  wall.noise = robust_sigma(points, &above_floor, wall, options, ws);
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
  const double band = std::clamp(3 * robust_sigma(points, nullptr, plane, options, ws),
                                 options.wall_threshold_min, options.wall_threshold_max);
  inliers.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!environment[i] && h[i] > options.floor_threshold &&
        std::abs(plane.normal_W.dot(points[i]) - plane.offset) < band)
      inliers.push_back(static_cast<int>(i));
  if (static_cast<int>(inliers.size()) < options.min_plane_points) return false;
  fit_plane(points, inliers, toward, plane);
  plane.noise = robust_sigma(points, nullptr, plane, options, ws);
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
  std::array<double, 2> face;
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;
    // The face: the median of the strip's outermost points on this side.
    double edge = 0;
    for (double v : strip_x) edge = std::max(edge, sign * (v - mid));
    std::vector<double>& outer = ws.outer;
    outer.clear();
    for (double v : strip_x)
      if (sign * (v - mid) > edge - kFaceBand) outer.push_back(v);
    face[side] = median(outer);
  }
  // A face's noise is measured from behind it, short of the other face.
  PerceptionOptions face_options = options;
  face_options.noise_window =
      std::clamp(0.4 * std::abs(face[1] - face[0]), kFaceBand, options.noise_window);
  for (int side = 0; side < 2; ++side)
    if (!fit_divider_face(points, x, h, environment, face[side],
                          (side == 0 ? -1.0 : 1.0) * box.x_axis, box.y_axis, y_front, y_back,
                          face_options, ws, faces[side]))
      return;
  // The slab: behind both faces.
  std::array<double, 2> band;
  for (int side = 0; side < 2; ++side)
    band[side] =
        std::clamp(3 * faces[side].noise, options.wall_threshold_min, options.wall_threshold_max);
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
    return Status::error(
        "cloud has " + std::to_string(points.size()) + " finite points" +
        (diag.dropped_non_finite > 0
             ? " (" + std::to_string(diag.dropped_non_finite) + " non-finite dropped)"
             : std::string()) +
        ": need at least " + std::to_string(options.min_points));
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
  d.reduced_points = d.sparse_points = d.plane_noise_clusters = d.floating_clusters = 0;
  d.shelf_yaw = d.cuboid_residual = d.cylinder_residual = d.shape_margin = d.inlier_share = 0.0;
  d.floor_tilt = d.floor_noise = 0.0;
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

namespace {

// The input points that point i (of ws.points) stands for, appended to `out`.
void emit(const PerceptionScratch& ws, int i, std::vector<int>& out) {
  if (ws.group_offset.empty()) {
    out.push_back(ws.index[static_cast<std::size_t>(i)]);
    return;
  }
  for (int k = ws.group_offset[static_cast<std::size_t>(i)];
       k < ws.group_offset[static_cast<std::size_t>(i) + 1]; ++k)
    out.push_back(ws.group_members[static_cast<std::size_t>(k)]);
}

// The result, computed in a frame rotated by R_LW, brought back to W.
void rotate_result(const Eigen::Matrix3d& R_WL, PerceptionResult& r) {
  const Eigen::Isometry3d X_WL(R_WL);
  for (ObjectPrimitive* o : {&r.object, &r.cuboid_fit, &r.cylinder_fit}) o->X_WO = X_WL * o->X_WO;
  for (EnvironmentPlane& p : r.planes) {
    p.normal_W = R_WL * p.normal_W;
    p.centre_W = R_WL * p.centre_W;
    p.axis_u_W = R_WL * p.axis_u_W;
    p.axis_v_W = R_WL * p.axis_v_W;
  }
  for (ContactCandidate& c : r.contacts) c.p_WC = R_WL * c.p_WC;
  r.diagnostics.shelf_yaw = std::atan2(R_WL(1, 0) * std::cos(r.diagnostics.shelf_yaw) +
                                           R_WL(1, 1) * std::sin(r.diagnostics.shelf_yaw),
                                       R_WL(0, 0) * std::cos(r.diagnostics.shelf_yaw) +
                                           R_WL(0, 1) * std::sin(r.diagnostics.shelf_yaw));
}

// Lowest point of the primitive along the unit `up`, from its centre.
double extent_along(const ObjectPrimitive& o, const Eigen::Vector3d& up) {
  const Eigen::Matrix3d R = o.X_WO.linear();
  const Eigen::Vector3d h = 0.5 * o.dimensions;
  if (o.type == PrimitiveType::kCylinder) {
    const double c = std::abs(R.col(2).dot(up));
    return h.z() * c + h.x() * std::sqrt(std::max(0.0, 1 - c * c));
  }
  return h.x() * std::abs(R.col(0).dot(up)) + h.y() * std::abs(R.col(1).dot(up)) +
         h.z() * std::abs(R.col(2).dot(up));
}

// A floor fitted on a level shelf reads up to about 0.2° off (its band holds the object's lowest
// points); beyond this the cloud is levelled (0.5°: 0.9 mm over a 10 cm object).
constexpr double kLevelAbove = 0.5 * M_PI / 180;

Status perceive_once(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                     PerceptionWorkspace& workspace, PerceptionResult& result, int levels) {
  clear_result(result);
  PerceptionScratch& ws = workspace.scratch();
  PerceptionDiagnostics& diag = result.diagnostics;
  std::vector<Eigen::Vector3d>& points = ws.points;
  std::vector<int>& index = ws.index;
  PIVOT_RETURN_IF_ERROR(check_input(points_W, options, points, index, diag));
  ws.group_offset.clear();
  if (options.reduce_above > 0 && options.reduce_voxel > 0 &&
      static_cast<int>(points.size()) > options.reduce_above) {
    if (internal::reduce_cloud(options.reduce_voxel, points, index, ws.group_offset,
                               ws.group_members))
      diag.reduced_points = static_cast<int>(points.size());
    else
      diag.warnings.push_back("the cloud is too large to reduce at reduce_voxel; not reduced");
  }
  const std::size_t n = points.size();

  // Scene box: yaw from the footprint, x along the long side.
  diag.shelf_yaw = footprint_yaw(points, ws);
  SceneBox box = scene_box(points, diag.shelf_yaw);
  // The bottom: the 0.2 % lowest point less a margin, so that stray points below the floor
  // (a flying pixel, a reflection) do not push the floor out of the search window.
  std::vector<double>& heights = ws.heights;
  heights.resize(n);
  for (std::size_t i = 0; i < n; ++i) heights[i] = points[i].z();
  const std::size_t low_rank = n / 500;
  std::nth_element(heights.begin(), heights.begin() + low_rank, heights.end());
  const double z_lo = heights[low_rank] - 0.01;

  // Floor: the densest horizontal layer near the bottom, refined by least squares.
  for (std::size_t i = 0; i < n; ++i) heights[i] = points[i].z() - z_lo;
  double floor_peak = 0;
  if (!histogram_peak(heights, 0.07, 0.002, false, ws.histogram, floor_peak))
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
  const Eigen::Vector3d opening(std::cos(diag.shelf_yaw), std::sin(diag.shelf_yaw), 0.0);
  fit_plane(points, floor_inliers, Eigen::Vector3d::UnitZ(), floor, &opening);
  // Refitted once on the points within 3 robust standard deviations (at least 4 mm): a tilted
  // floor's layer is only a strip of it.
  {
    const double sigma = robust_sigma(points, nullptr, floor, options, ws);
    const double band = std::max(3 * sigma, 0.004);
    floor_inliers.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (std::abs(floor.normal_W.dot(points[i]) - floor.offset) < band)
        floor_inliers.push_back(static_cast<int>(i));
    if (static_cast<int>(floor_inliers.size()) >= options.min_plane_points)
      fit_plane(points, floor_inliers, Eigen::Vector3d::UnitZ(), floor, &opening);
  }
  diag.floor_tilt = std::acos(std::clamp(floor.normal_W.z(), -1.0, 1.0));
  if (diag.floor_tilt > options.max_floor_tilt)
    return Status::error(
        format("the floor is %.1f degrees from level", diag.floor_tilt * 180 / M_PI) +
        format(" (at most %.1f): is the cloud in a world frame with z up?",
               options.max_floor_tilt * 180 / M_PI));
  if (levels > 0 && diag.floor_tilt > kLevelAbove) {
    // Level the cloud from the floor plane and perceive it again (levelling once more if the first
    // floor, found in a tilted cloud, was itself off); the result comes back in W.
    const Eigen::Matrix3d R_LW =
        Eigen::Quaterniond::FromTwoVectors(floor.normal_W, Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    const Eigen::Matrix3f R = R_LW.cast<float>();
    ws.levelled.resize(points_W.size());
    for (std::size_t i = 0; i < points_W.size(); ++i) ws.levelled[i] = R * points_W[i];
    // (A second levelling rotates ws.levelled in place: nothing reads this pass's input after.)
    const Status st = perceive_once(ws.levelled, options, workspace, result, levels - 1);
    rotate_result(R_LW.transpose(), result);
    if (!result.planes.empty())
      result.diagnostics.floor_tilt =
          std::acos(std::clamp(result.planes[0].normal_W.z(), -1.0, 1.0));
    if (levels == 2)
      result.diagnostics.warnings.push_back(
          format("the floor was %.2f degrees from level: the cloud was levelled from it",
                 result.diagnostics.floor_tilt * 180 / M_PI));
    return st;
  }
  floor.noise = robust_sigma(points, nullptr, floor, options, ws);
  diag.floor_noise = floor.noise;
  // The floor band: 3 robust standard deviations, so that low objects stay above it; at most
  // floor_threshold.
  const double floor_band =
      std::clamp(3 * floor.noise, options.wall_threshold_min, options.floor_threshold);
  std::vector<char>&environment = ws.environment, &above_floor = ws.above_floor;
  environment.assign(n, 0);
  above_floor.assign(n, 0);
  std::vector<double>& h = ws.h;
  h.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    h[i] = floor.normal_W.dot(points[i]) - floor.offset;
    environment[i] = h[i] < floor_band;
    above_floor[i] = !environment[i];
  }
  // The top of the scene: the 0.1 % highest point above the floor.
  double h_top = 0;
  {
    std::vector<double>& sorted_h = ws.residuals;
    sorted_h.assign(h.begin(), h.end());
    const std::size_t rank = n - 1 - n / 1000;
    std::nth_element(sorted_h.begin(), sorted_h.begin() + rank, sorted_h.end());
    h_top = sorted_h[rank];
  }

  // Sparse points off the floor are flying pixels (a depth between a silhouette and what lies
  // behind it) or specks: fewer than sparse_neighbours others within sparse_radius, where a
  // surface sampled at the standard density has a dozen. They are dropped before the walls, the
  // divider and the object are looked for (and are in neither index list of the result).
  std::vector<char>& dropped = ws.dropped;
  dropped.assign(n, 0);
  if (options.sparse_neighbours > 0) {
    std::vector<Eigen::Vector3d>& off_floor = ws.candidates;
    std::vector<int>& off_index = ws.candidate_index;
    off_floor.clear();
    off_index.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (above_floor[i]) off_floor.push_back(points[i]), off_index.push_back(static_cast<int>(i));
    internal::VoxelGrid& grid = ws.fit.grid;
    grid.build(off_floor, options.sparse_radius);
    const double r2 = options.sparse_radius * options.sparse_radius;
    for (std::size_t k = 0; k < off_floor.size(); ++k) {
      const Eigen::Vector3i c = grid.cell_of(off_floor[k]);
      // Counted until there are enough (the point itself is counted, hence -1); the point's own
      // cube first, where most neighbours are.
      int neighbours = -1;
      for (int cube = 0; cube < 27 && neighbours < options.sparse_neighbours; ++cube) {
        const int step = (cube + 13) % 27;  // 13: the centre cube (0, 0, 0)
        int begin = 0, end = 0;
        grid.range(c.x() + step / 9 - 1, c.y() + (step / 3) % 3 - 1, c.z() + step % 3 - 1, begin,
                   end);
        for (int q = begin; q < end && neighbours < options.sparse_neighbours; ++q)
          neighbours += (off_floor[grid.order()[q]] - off_floor[k]).squaredNorm() <= r2;
      }
      if (neighbours < options.sparse_neighbours) {
        const std::size_t i = static_cast<std::size_t>(off_index[k]);
        dropped[i] = 1;
        above_floor[i] = 0;
        environment[i] = 1;  // out of every search below; not reported
        ++diag.sparse_points;
      }
    }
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
  // The board ends at the walls standing on it: floor points seen at a grazing angle next to a
  // wall's foot are carried by the depth noise past its face, and would stretch the patch under it.
  for (int s : {left, right, back}) {
    if (!found[s]) continue;
    const Eigen::Vector3d e = -walls[s].normal_W;  // out of the shelf, through the wall
    const double reach = floor.centre_W.dot(e) +
                         std::abs(floor.axis_u_W.dot(e)) * floor.half_size(0) +
                         std::abs(floor.axis_v_W.dot(e)) * floor.half_size(1);
    const double past = reach + walls[s].offset;  // the face lies at e · p = −offset
    const bool along_u = std::abs(floor.axis_u_W.dot(e)) >= std::abs(floor.axis_v_W.dot(e));
    const Eigen::Vector3d axis = along_u ? floor.axis_u_W : floor.axis_v_W;
    const double cosine = std::abs(axis.dot(e));
    if (!(past > 0) || cosine < 0.7) continue;
    const double cut = std::min(past / cosine, floor.half_size(along_u ? 0 : 1));
    floor.half_size(along_u ? 0 : 1) -= cut / 2;
    floor.centre_W -= (cut / 2) * (axis.dot(e) > 0 ? axis : Eigen::Vector3d(-axis));
  }
  result.planes.push_back(floor);
  ws.plane_band.assign(1, floor_band);
  for (int s : {left, right, back}) {
    if (!found[s]) continue;
    result.planes.push_back(walls[s]);
    const double band =
        std::clamp(3 * walls[s].noise, options.wall_threshold_min, options.wall_threshold_max);
    ws.plane_band.push_back(band);
    for (std::size_t i = 0; i < n; ++i)
      if (walls[s].normal_W.dot(points[i]) - walls[s].offset < band) environment[i] = 1;
  }

  find_divider(points, floor, box, options, ws, environment, result.planes);
  while (ws.plane_band.size() < result.planes.size())
    ws.plane_band.push_back(std::clamp(3 * result.planes[ws.plane_band.size()].noise,
                                       options.wall_threshold_min, options.wall_threshold_max));
  // (find_divider fills ws.h with the same heights above the floor.)

  // Object: what is left, clustered by connectivity.
  std::vector<Eigen::Vector3d>& candidates = ws.candidates;
  std::vector<int>& candidate_index = ws.candidate_index;
  candidates.clear();
  candidate_index.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (dropped[i]) continue;
    if (environment[i]) {
      emit(ws, static_cast<int>(i), result.environment_indices);
    } else {
      candidates.push_back(points[i]);
      candidate_index.push_back(static_cast<int>(i));
    }
  }
  if (candidates.empty()) return Status::error("no object found: all points are on the shelf");
  cluster_points(candidates, options.cluster_distance, ws);
  // A cluster that hugs a plane is that plane's noise (the tail of a noisy floor or wall beyond
  // its band): 95 % of its points within plane_noise_bands × the plane's band of it. It goes back
  // to the environment (its size is set to 0 below, so it is neither counted nor kept).
  for (int c : ws.cluster_order) {
    if (ws.cluster_size[c] < options.min_object_points) continue;
    int members = 0;
    std::vector<int>& near = ws.counts;
    near.assign(result.planes.size(), 0);
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (ws.point_cluster[k] != c) continue;
      ++members;
      for (std::size_t q = 0; q < result.planes.size(); ++q) {
        const EnvironmentPlane& pl = result.planes[q];
        if (std::abs(pl.normal_W.dot(candidates[k]) - pl.offset) <
            options.plane_noise_bands * ws.plane_band[q])
          ++near[q];
      }
    }
    bool noise = false;
    for (std::size_t q = 0; q < result.planes.size() && !noise; ++q)
      noise = near[q] >= 0.95 * members;
    // A cluster that floats (its lowest point above half the scene's height) cannot be an object
    // resting on the floor: it is a piece of the shelf, a top board's front edge, a wall's top.
    double lowest = INFINITY;
    for (std::size_t k = 0; k < candidates.size(); ++k)
      if (ws.point_cluster[k] == c)
        lowest = std::min(lowest, floor.normal_W.dot(candidates[k]) - floor.offset);
    const bool floating = lowest > std::max(0.06, 0.5 * h_top);
    if (noise || floating) {
      ws.cluster_size[c] = -ws.cluster_size[c];  // marked: returned to the environment
      ++(noise ? diag.plane_noise_clusters : diag.floating_clusters);
    }
  }
  // Largest first again, ties by id (std::sort: stable_sort would allocate).
  std::sort(ws.cluster_order.begin(), ws.cluster_order.end(), [&](int a, int b) {
    return ws.cluster_size[a] != ws.cluster_size[b] ? ws.cluster_size[a] > ws.cluster_size[b]
                                                    : a < b;
  });
  for (int c : ws.cluster_order) {
    if (ws.cluster_size[c] < 0) continue;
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
      emit(ws, candidate_index[c], result.object_indices);
    } else {
      emit(ws, candidate_index[c], result.environment_indices);
    }
  }

  // Both fits; the smaller mean surface distance wins.
  std::vector<Eigen::Vector3d>& normals = ws.normals;
  std::vector<char>& valid = ws.valid;
  // The normals' neighbourhood grows with the noise: a flat patch passes the planarity test
  // while the noise is under about a tenth of its radius.
  const double normal_radius = std::max(options.normal_radius, 8 * floor.noise);
  internal::estimate_normals(object_points, normal_radius, ws.fit, normals, valid);
  diag.points_with_normals = static_cast<int>(std::count(valid.begin(), valid.end(), 1));
  const internal::FloorConstraint floor_constraint{floor.normal_W, floor.offset};
  if (!internal::fit_cuboid(object_points, normals, valid, floor_constraint,
                            options.normal_cluster_angle, ws.fit, result.cuboid_fit))
    return Status::error("object has no planar patches to fit (" +
                         std::to_string(object_points.size()) + " points)");
  internal::fit_cylinder(object_points, normals, valid, floor_constraint, result.cuboid_fit, ws.fit,
                         result.cylinder_fit);
  // Inliers: within 2.5 noise standard deviations of the surface (at least 3 mm).
  const double inlier_distance = std::max(0.003, 2.5 * floor.noise);
  double cuboid_share = 0, cylinder_share = 0;
  diag.cuboid_residual =
      internal::surface_residual(object_points, result.cuboid_fit, inlier_distance, &cuboid_share);
  diag.cylinder_residual = internal::surface_residual(object_points, result.cylinder_fit,
                                                      inlier_distance, &cylinder_share);
  const bool cuboid = diag.cuboid_residual <= diag.cylinder_residual;
  result.object = cuboid ? result.cuboid_fit : result.cylinder_fit;
  const double best = std::min(diag.cuboid_residual, diag.cylinder_residual);
  const double other = std::max(diag.cuboid_residual, diag.cylinder_residual);
  diag.shape_margin = other > 0 ? 1.0 - best / other : 0.0;
  diag.inlier_share = cuboid ? cuboid_share : cylinder_share;
  result.object.confidence = diag.shape_margin;

  // Estimates that cannot be right are errors, not results: a side longer than the scene's box
  // (shelf walls included), or a bottom below the floor.
  {
    std::array<double, 3> sides = {result.object.dimensions.x(), result.object.dimensions.y(),
                                   result.object.dimensions.z()};
    std::array<double, 3> room = {box.hi_x - box.lo_x, box.hi_y - box.lo_y, h_top};
    std::sort(sides.begin(), sides.end());
    std::sort(room.begin(), room.end());
    for (int k = 0; k < 3; ++k)
      if (sides[k] > room[k] + 0.01)
        return Status::error(
            format("the estimate (%.0f", result.object.dimensions.x() * 1e3) +
            format(" x %.0f", result.object.dimensions.y() * 1e3) +
            format(" x %.0f mm) cannot be in this shelf", result.object.dimensions.z() * 1e3) +
            format(" (its box is %.0f", room[2] * 1e3) + format(" x %.0f", room[1] * 1e3) +
            format(" x %.0f mm): the object is merged with something else", room[0] * 1e3));
    const double bottom = floor.normal_W.dot(result.object.X_WO.translation()) - floor.offset -
                          extent_along(result.object, floor.normal_W);
    if (bottom < -0.01)
      return Status::error(
          format("the estimate's bottom is %.0f mm below the floor", -bottom * 1e3));
  }

  contact_candidates(options, ws, result);
  return Status::ok();
}

}  // namespace

logs::Status perceive(std::span<const Eigen::Vector3f> points_W, const PerceptionOptions& options,
                      PerceptionWorkspace& workspace, PerceptionResult& result) {
  return perceive_once(points_W, options, workspace, result, 2);
}

Status perceive_depth(std::span<const DepthFrame> frames, const TsdfOptions& fusion,
                      const PerceptionOptions& options, PerceptionWorkspace& workspace,
                      PerceptionResult& result) {
  clear_result(result);
  std::span<const DepthFrame> fused_frames = frames;
  if (fusion.remove_depth_edges) {
    // Flying pixels off a copy of each frame (the caller's images stay as they are).
    PerceptionScratch& ws = workspace.scratch();
    ws.edge_depth.resize(frames.size());
    ws.edge_frames.assign(frames.begin(), frames.end());
    for (std::size_t f = 0; f < frames.size(); ++f) {
      const PinholeIntrinsics& k = frames[f].intrinsics;
      // A malformed frame is left as it is, for fuse_depth_frames to name.
      if (k.width <= 0 || k.height <= 0 ||
          frames[f].depth.size() != static_cast<std::size_t>(k.width) * k.height)
        continue;
      ws.edge_depth[f].assign(frames[f].depth.begin(), frames[f].depth.end());
      const Status st = remove_depth_edges(k.width, k.height, ws.edge_depth[f], fusion.depth_edges);
      if (!st.is_ok())
        return st.with_context("fusing depth images: depth frame " + std::to_string(f));
      ws.edge_frames[f].depth = ws.edge_depth[f];
    }
    fused_frames = ws.edge_frames;
  }
  const Status fused = fuse_depth_frames(fused_frames, fusion, workspace.volume,
                                         workspace.fused_points_W, workspace.fused_normals_W);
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
