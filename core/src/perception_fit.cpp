// Voxel grid, PCA normals, and the cuboid and cylinder fits of perception (appendix A).
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "perception_internal.hpp"

namespace pivot::internal {
namespace {

constexpr int kKeyBias = 1 << 20;

// Robust extent of values: the [q, 1 - q] quantiles (scratch is reused).
void trimmed_range(std::vector<double>& scratch, double q, double& lo, double& hi) {
  const auto n = static_cast<std::ptrdiff_t>(scratch.size());
  const auto k = std::min<std::ptrdiff_t>(n - 1, static_cast<std::ptrdiff_t>(q * n));
  std::nth_element(scratch.begin(), scratch.begin() + k, scratch.end());
  lo = scratch[k];
  std::nth_element(scratch.begin(), scratch.begin() + (n - 1 - k), scratch.end());
  hi = scratch[n - 1 - k];
}

double median(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Face positions along unit axis d: trimmed extremes, then each refined to the median of the
// points near it whose normals are parallel to d (unbiased by noise when the face is seen).
void face_positions(const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                    const Eigen::Vector3d& d, FitScratch& fs, double& lo, double& hi) {
  std::vector<double>& s = fs.s;
  s.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) s[i] = d.dot(points[i]);
  fs.sorted.assign(s.begin(), s.end());
  trimmed_range(fs.sorted, 0.005, lo, hi);
  constexpr double kBand = 0.008;
  const double cos_parallel = std::cos(0.35);
  std::vector<double>&near_lo = fs.near_lo, &near_hi = fs.near_hi;
  near_lo.clear();
  near_hi.clear();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!valid[i] || std::abs(normals[i].dot(d)) < cos_parallel) continue;
    if (s[i] < lo + kBand) near_lo.push_back(s[i]);
    if (s[i] > hi - kBand) near_hi.push_back(s[i]);
  }
  constexpr std::size_t kMinFace = 15;
  if (near_lo.size() >= kMinFace) lo = median(near_lo);
  if (near_hi.size() >= kMinFace) hi = median(near_hi);
}

// The object rests on the floor: along an axis within 10° of the floor normal, move the face
// toward the floor onto it (the bottom is hidden and its band was labelled floor).
void extend_to_floor(const Eigen::Vector3d& d, const Eigen::Vector3d& centre_other,
                     const FloorConstraint& floor, double& lo, double& hi) {
  const double c = d.dot(floor.normal);
  if (std::abs(c) < std::cos(0.175)) return;
  // s where the axis line through centre_other (the box centre off this axis) meets the floor.
  const double s_floor = (floor.offset - floor.normal.dot(centre_other)) / c;
  if (c > 0)
    lo = s_floor;
  else
    hi = s_floor;
}

// Principal eigenvector of sum(n nᵀ) over normals within angle of seed (sign-insensitive).
Eigen::Vector3d refine_direction(const std::vector<Eigen::Vector3d>& normals,
                                 const std::vector<char>& usable, Eigen::Vector3d seed,
                                 double cos_angle, int& count) {
  for (int iteration = 0; iteration < 3; ++iteration) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    count = 0;
    for (std::size_t i = 0; i < normals.size(); ++i) {
      if (!usable[i] || std::abs(normals[i].dot(seed)) < cos_angle) continue;
      M.noalias() += normals[i] * normals[i].transpose();
      ++count;
    }
    if (count == 0) return seed;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(M);
    seed = eig.eigenvectors().col(2).normalized();
  }
  return seed;
}

// Most populated direction among usable normals, seeds strided over the normals; directions
// within min_sin of `avoid` (when given) are skipped.
bool densest_direction(const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& usable,
                       double cos_angle, const Eigen::Vector3d* avoid, FitScratch& fs,
                       Eigen::Vector3d& best, int& best_count) {
  std::vector<int>& candidates = fs.candidates;
  candidates.clear();
  for (std::size_t i = 0; i < normals.size(); ++i)
    if (usable[i]) candidates.push_back(static_cast<int>(i));
  if (candidates.empty()) return false;
  constexpr std::size_t kSeeds = 160;
  const std::size_t stride = std::max<std::size_t>(1, candidates.size() / kSeeds);
  best_count = 0;
  for (std::size_t c = 0; c < candidates.size(); c += stride) {
    const Eigen::Vector3d& seed = normals[candidates[c]];
    if (avoid && std::abs(seed.dot(*avoid)) > std::cos(0.785)) continue;
    int count = 0;
    for (int j : candidates) count += std::abs(normals[j].dot(seed)) >= cos_angle;
    if (count > best_count) {
      best_count = count;
      best = seed;
    }
  }
  if (best_count == 0) return false;
  best = refine_direction(normals, usable, best, cos_angle, best_count);
  return true;
}

// Orders the columns of an orthonormal frame so that the most vertical axis is z, pointing up,
// and the frame is right-handed.
Eigen::Matrix3d upright_frame(Eigen::Matrix3d R) {
  int vertical = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(R(2, k)) > std::abs(R(2, vertical))) vertical = k;
  R.col(vertical).swap(R.col(2));
  if (R(2, 2) < 0) R.col(2) = -R.col(2);
  if (R(0, 0) < 0) R.col(0) = -R.col(0);
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

// Box with the given orthonormal axes fitted to the points: centre and sizes.
void box_on_axes(const std::vector<Eigen::Vector3d>& points,
                 const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                 const FloorConstraint& floor, const Eigen::Matrix3d& R, FitScratch& fs,
                 Eigen::Vector3d& centre, Eigen::Vector3d& size) {
  Eigen::Vector3d lo, hi;
  for (int k = 0; k < 3; ++k) face_positions(points, normals, valid, R.col(k), fs, lo(k), hi(k));
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d centre_other = Eigen::Vector3d::Zero();
    for (int j = 0; j < 3; ++j)
      if (j != k) centre_other += R.col(j) * 0.5 * (lo(j) + hi(j));
    extend_to_floor(R.col(k), centre_other, floor, lo(k), hi(k));
  }
  centre = R * (0.5 * (lo + hi));
  size = hi - lo;
}

}  // namespace

void KeyTable::reset(std::size_t entries) {
  std::size_t capacity = 16;
  while (capacity < 2 * entries) capacity *= 2;
  if (keys_.size() < capacity) {
    keys_.resize(capacity);
    values_.resize(capacity);
  }
  mask_ = keys_.size() - 1;
  std::fill(keys_.begin(), keys_.end(), kEmpty);
}

namespace {
std::size_t slot_of(std::uint64_t key) {
  key ^= key >> 33;
  key *= 0xff51afd7ed558ccdULL;
  key ^= key >> 33;
  return static_cast<std::size_t>(key);
}
}  // namespace

void KeyTable::insert(std::uint64_t key, int value) {
  std::size_t slot = slot_of(key) & mask_;
  while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
  keys_[slot] = key;
  values_[slot] = value;
}

int KeyTable::find(std::uint64_t key) const {
  if (keys_.empty()) return -1;
  for (std::size_t slot = slot_of(key) & mask_;; slot = (slot + 1) & mask_) {
    if (keys_[slot] == key) return values_[slot];
    if (keys_[slot] == kEmpty) return -1;
  }
}

std::uint64_t VoxelGrid::key(int x, int y, int z) {
  const auto u = [](int v) { return static_cast<std::uint64_t>(v + kKeyBias) & 0x1FFFFF; };
  return (u(x) << 42) | (u(y) << 21) | u(z);
}

Eigen::Vector3i VoxelGrid::cell_of(const Eigen::Vector3d& p) const {
  return {static_cast<int>(std::floor(p.x() / cell_)), static_cast<int>(std::floor(p.y() / cell_)),
          static_cast<int>(std::floor(p.z() / cell_))};
}

void VoxelGrid::build(const std::vector<Eigen::Vector3d>& points, double cell) {
  cell_ = cell;
  keyed_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3i c = cell_of(points[i]);
    keyed_[i] = {key(c.x(), c.y(), c.z()), static_cast<int>(i)};
  }
  std::sort(keyed_.begin(), keyed_.end());
  order_.resize(points.size());
  voxels_.clear();
  for (std::size_t i = 0; i < keyed_.size();) {
    std::size_t j = i;
    while (j < keyed_.size() && keyed_[j].first == keyed_[i].first) {
      order_[j] = keyed_[j].second;
      ++j;
    }
    voxels_.push_back(Voxel{keyed_[i].first, static_cast<int>(i), static_cast<int>(j)});
    i = j;
  }
  table_.reset(voxels_.size());
  for (std::size_t v = 0; v < voxels_.size(); ++v)
    table_.insert(voxels_[v].key, static_cast<int>(v));
}

void VoxelGrid::range(int x, int y, int z, int& begin, int& end) const {
  const int v = voxel_index(x, y, z);
  if (v < 0) {
    begin = end = 0;
    return;
  }
  begin = voxels_[v].begin;
  end = voxels_[v].end;
}

void estimate_normals(const std::vector<Eigen::Vector3d>& points, double radius,
                      FitScratch& scratch, std::vector<Eigen::Vector3d>& normals,
                      std::vector<char>& valid) {
  VoxelGrid& grid = scratch.grid;
  grid.build(points, radius);
  normals.assign(points.size(), Eigen::Vector3d::UnitZ());
  valid.assign(points.size(), 0);
  const double r2 = radius * radius;
  constexpr int kMinNeighbours = 6;
  constexpr double kMaxCurvature = 0.04;  // λ_min / Σλ of a flat patch with noise
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const Eigen::Vector3i c = grid.cell_of(p);
    // Accumulate first and second moments about p (no per-point allocation).
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          int begin = 0, end = 0;
          grid.range(c.x() + dx, c.y() + dy, c.z() + dz, begin, end);
          for (int k = begin; k < end; ++k) {
            const Eigen::Vector3d q = points[grid.order()[k]] - p;
            if (q.squaredNorm() > r2) continue;
            sum += q;
            scatter.noalias() += q * q.transpose();
            ++n;
          }
        }
    if (n < kMinNeighbours) continue;
    const Eigen::Vector3d mean = sum / n;
    const Eigen::Matrix3d cov = scatter / n - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    const double total = eig.eigenvalues().sum();
    if (total <= 0 || eig.eigenvalues()(0) / total > kMaxCurvature) continue;
    normals[i] = eig.eigenvectors().col(0).normalized();
    valid[i] = 1;
  }
}

Eigen::Vector3d min_area_side(const std::vector<Eigen::Vector3d>& points,
                              const Eigen::Vector3d& axis, FitScratch& fs) {
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  std::vector<Eigen::Vector2d>& p = fs.xy;
  p.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) p[i] = {e1.dot(points[i]), e2.dot(points[i])};
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return e1;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d>& hull = fs.hull;
  hull.resize(2 * p.size());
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
  double best_area = INFINITY;
  Eigen::Vector2d best(1, 0);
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
    if (area < best_area) best_area = area, best = u;
  }
  return (best.x() * e1 + best.y() * e2).normalized();
}

bool fit_cuboid(const std::vector<Eigen::Vector3d>& points,
                const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                const FloorConstraint& floor, double cluster_angle, FitScratch& fs,
                ObjectPrimitive& cuboid) {
  const double cos_angle = std::cos(cluster_angle);
  Eigen::Vector3d d1, d2;
  int count1 = 0, count2 = 0;
  if (!densest_direction(normals, valid, cos_angle, nullptr, fs, d1, count1)) return false;
  // Second cluster: among normals outside the first, far from d1.
  std::vector<char>& rest = fs.rest;
  rest.assign(valid.begin(), valid.end());
  for (std::size_t i = 0; i < normals.size(); ++i)
    if (rest[i] && std::abs(normals[i].dot(d1)) >= cos_angle) rest[i] = 0;
  const bool second = densest_direction(normals, rest, cos_angle, &d1, fs, d2, count2);
  // A flat object lying on the floor shows its top face and barely any side (a 9 mm box's sides
  // are half inside the floor band): the sides' normals are too few to give the turn, so the
  // footprint's minimum-area rectangle gives it.
  constexpr double kFewSideNormals = 0.15;
  if (std::abs(d1.dot(floor.normal)) > std::cos(cluster_angle) &&
      (!second || count2 < kFewSideNormals * count1)) {
    d2 = min_area_side(points, floor.normal, fs);
  } else if (!second) {
    // One visible face direction only: take any perpendicular.
    d2 = d1.unitOrthogonal();
  }
  d2 = (d2 - d2.dot(d1) * d1).normalized();
  Eigen::Matrix3d R;
  R.col(0) = d1;
  R.col(1) = d2;
  R.col(2) = d1.cross(d2);
  R = upright_frame(R);
  Eigen::Vector3d centre, size;
  box_on_axes(points, normals, valid, floor, R, fs, centre, size);
  cuboid.type = PrimitiveType::kCuboid;
  cuboid.dimensions = size;
  cuboid.X_WO = Eigen::Isometry3d::Identity();
  cuboid.X_WO.linear() = R;
  cuboid.X_WO.translation() = centre;
  return true;
}

namespace {

// Volume of the box on axes R around the points and their copies turned 90° about axis k.
double rotated_union_volume(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3d& R,
                            const Eigen::Vector3d& centre, int k, std::vector<double>& scratch) {
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(M_PI / 2, R.col(k)).toRotationMatrix();
  double volume = 1.0;
  for (int j = 0; j < 3; ++j) {
    scratch.clear();
    for (const Eigen::Vector3d& p : points) {
      scratch.push_back(R.col(j).dot(p));
      scratch.push_back(R.col(j).dot(centre + turn * (p - centre)));
    }
    double lo = 0, hi = 0;
    trimmed_range(scratch, 0.005, lo, hi);
    volume *= hi - lo;
  }
  return volume;
}

// Geometric least-squares circle through 2D points: algebraic (Kåsa) start, Gauss-Newton steps.
bool fit_circle(const std::vector<Eigen::Vector2d>& xy, Eigen::Vector2d& centre, double& radius) {
  if (xy.size() < 10) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  const Eigen::Vector2d origin = xy.front();
  for (const Eigen::Vector2d& q0 : xy) {
    const Eigen::Vector2d q = q0 - origin;
    const Eigen::Vector3d row(q.x(), q.y(), 1.0);
    A.noalias() += row * row.transpose();
    b += row * -q.squaredNorm();
  }
  const Eigen::Vector3d def = A.ldlt().solve(b);
  centre = origin + Eigen::Vector2d(-def(0) / 2, -def(1) / 2);
  radius = std::sqrt(std::max(0.0, (centre - origin).squaredNorm() - def(2)));
  for (int iteration = 0; iteration < 10; ++iteration) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& q : xy) {
      const Eigen::Vector2d d = q - centre;
      const double rho = d.norm();
      if (rho < 1e-12) continue;
      const Eigen::Vector3d J(-d.x() / rho, -d.y() / rho, -1.0);
      JtJ.noalias() += J * J.transpose();
      Jtr += J * (rho - radius);
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    centre += step.head<2>();
    radius += step(2);
    if (step.norm() < 1e-9) break;
  }
  return std::isfinite(radius) && radius > 0;
}

}  // namespace

namespace {

// A cylinder about (a refinement of) `seed`: the side normals tilt the axis, a resting cylinder's
// axis within kSnapAngle of upright or of level is snapped there (it stands or lies on the
// floor), the radius comes from a circle fit to the side points and the height from the box.
void cylinder_about(const std::vector<Eigen::Vector3d>& points,
                    const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                    const FloorConstraint& floor, Eigen::Vector3d axis, FitScratch& fs,
                    ObjectPrimitive& cylinder) {
  constexpr double kSideCos = 0.35, kSnapAngle = 0.21;  // 12°
  for (int iteration = 0; iteration < 2; ++iteration) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    int n = 0;
    for (std::size_t i = 0; i < normals.size(); ++i) {
      if (!valid[i] || std::abs(normals[i].dot(axis)) > kSideCos) continue;
      M.noalias() += normals[i] * normals[i].transpose();
      ++n;
    }
    if (n < 30) break;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(M);
    const Eigen::Vector3d refined = eig.eigenvectors().col(0);
    if (std::abs(refined.dot(axis)) < std::cos(0.35)) break;
    axis = refined.dot(axis) > 0 ? refined : -refined;
  }
  const double up = axis.dot(floor.normal);
  if (std::abs(up) > std::cos(kSnapAngle))
    axis = up > 0 ? floor.normal : Eigen::Vector3d(-floor.normal);
  else if (std::abs(up) < std::sin(kSnapAngle))
    axis = (axis - up * floor.normal).normalized();
  if (axis.z() < 0) axis = -axis;
  Eigen::Matrix3d R;
  R.col(2) = axis.normalized();
  R.col(0) = (std::abs(R(2, 2)) > 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ());
  R.col(0) = (R.col(0) - R.col(0).dot(R.col(2)) * R.col(2)).normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  // Circle in the plane normal to the axis, from the side points.
  std::vector<Eigen::Vector2d>& xy = fs.xy;
  xy.clear();
  for (std::size_t i = 0; i < points.size(); ++i)
    if (valid[i] && std::abs(normals[i].dot(axis)) < kSideCos)
      xy.emplace_back(R.col(0).dot(points[i]), R.col(1).dot(points[i]));
  Eigen::Vector2d c2;
  double radius = 0;
  Eigen::Vector3d box_centre, box_size;
  box_on_axes(points, normals, valid, floor, R, fs, box_centre, box_size);
  if (!fit_circle(xy, c2, radius) || radius > box_size.head<2>().maxCoeff()) {
    radius = 0.25 * (box_size(0) + box_size(1));
    c2 = Eigen::Vector2d(R.col(0).dot(box_centre), R.col(1).dot(box_centre));
  }
  const double s_mid = R.col(2).dot(box_centre);
  cylinder.type = PrimitiveType::kCylinder;
  cylinder.dimensions = Eigen::Vector3d(2 * radius, 2 * radius, box_size(2));
  cylinder.X_WO = Eigen::Isometry3d::Identity();
  cylinder.X_WO.linear() = R;
  cylinder.X_WO.translation() = R * Eigen::Vector3d(c2.x(), c2.y(), s_mid);
}

}  // namespace

void fit_cylinder(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, const std::vector<char>& valid,
                  const FloorConstraint& floor, const ObjectPrimitive& cuboid, FitScratch& fs,
                  ObjectPrimitive& cylinder) {
  const Eigen::Matrix3d R_box = cuboid.X_WO.linear();
  const Eigen::Vector3d centre_box = cuboid.X_WO.translation();
  // Paper step: the candidate axis whose rotated union has the smallest box.
  std::vector<double>& scratch = fs.values;
  int best = 0;
  double best_volume = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const double v = rotated_union_volume(points, R_box, centre_box, k, scratch);
    if (v < best_volume) {
      best_volume = v;
      best = k;
    }
  }
  cylinder_about(points, normals, valid, floor, R_box.col(best), fs, cylinder);
  // A squat cylinder (height near its diameter) leaves the volumes close: the other two axes
  // are tried too, and the cylinder nearest the points wins.
  double best_residual = surface_residual(points, cylinder);
  for (int k = 0; k < 3; ++k) {
    if (k == best) continue;
    ObjectPrimitive other;
    cylinder_about(points, normals, valid, floor, R_box.col(k), fs, other);
    const double residual = surface_residual(points, other);
    if (residual < best_residual) {
      best_residual = residual;
      cylinder = other;
    }
  }
}

double surface_residual(const std::vector<Eigen::Vector3d>& points,
                        const ObjectPrimitive& primitive, double inlier_distance,
                        double* inlier_share) {
  if (inlier_share) *inlier_share = 0.0;
  if (points.empty()) return 0.0;
  const Eigen::Isometry3d X_OW = primitive.X_WO.inverse();
  const Eigen::Vector3d half = 0.5 * primitive.dimensions;
  double total = 0;
  std::size_t inliers = 0;
  for (const Eigen::Vector3d& p_W : points) {
    const Eigen::Vector3d p = X_OW * p_W;
    double d = 0;
    if (primitive.type == PrimitiveType::kCuboid) {
      const Eigen::Vector3d q = p.cwiseAbs() - half;
      const double outside = q.cwiseMax(0.0).norm();
      d = outside > 0 ? outside : -q.maxCoeff();
    } else {
      const double radial = p.head<2>().norm() - half.x();
      const double axial = std::abs(p.z()) - half.z();
      if (radial > 0 || axial > 0)
        d = std::hypot(std::max(radial, 0.0), std::max(axial, 0.0));
      else
        d = std::min(-radial, -axial);
    }
    total += d;
    inliers += d <= inlier_distance;
  }
  if (inlier_share)
    *inlier_share = static_cast<double>(inliers) / static_cast<double>(points.size());
  return total / static_cast<double>(points.size());
}

}  // namespace pivot::internal
