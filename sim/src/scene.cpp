// Scene geometry, catalogue, validation and sampling. File I/O is in scene_file.cpp.
#include "pivot/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "scene_limits.hpp"

namespace pivot::sim {

Eigen::Isometry3d Shelf::X_WS() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = nominal_position + Eigen::Vector3d(offset.x(), offset.y(), 0.0);
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

const std::vector<CatalogueEntry>& object_catalogue() {
  // Extents and masses of the YCB objects (millimetres and grams in the source), as used by the
  // published data generation; cylinders as (diameter, diameter, height).
  static const std::vector<CatalogueEntry> kCatalogue = {
      {"cracker_box", ObjectShape::kCuboid, {0.1640, 0.2134, 0.0718}, 0.411},
      {"sugar_box", ObjectShape::kCuboid, {0.0927, 0.1763, 0.0451}, 0.514},
      {"potted_meat_can", ObjectShape::kCuboid, {0.1016, 0.0835, 0.0576}, 0.370},
      {"gelatin_box", ObjectShape::kCuboid, {0.0892, 0.0731, 0.0300}, 0.097},
      {"pudding_box", ObjectShape::kCuboid, {0.035, 0.110, 0.089}, 0.187},
      {"foam_brick", ObjectShape::kCuboid, {0.050, 0.075, 0.050}, 0.028},
      {"wood_block", ObjectShape::kCuboid, {0.085, 0.085, 0.200}, 0.729},
      {"tomato_soup_can", ObjectShape::kCylinder, {0.0677, 0.0677, 0.1019}, 0.349},
      {"master_chef_can", ObjectShape::kCylinder, {0.1024, 0.1024, 0.139}, 0.414},
      {"tuna_fish_can", ObjectShape::kCylinder, {0.085, 0.085, 0.0335}, 0.171},
  };
  return kCatalogue;
}

const CatalogueEntry* find_catalogue_entry(const std::string& name) {
  for (const auto& e : object_catalogue()) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

// --- shelf geometry -----------------------------------------------------------------------------

namespace {

Body board(const std::string& name, Label label, const Eigen::Isometry3d& X_WS,
           const Eigen::Vector3d& center_S, const Eigen::Vector3d& size) {
  Body b;
  b.name = name;
  b.label = label;
  b.mesh = make_box_mesh(size);
  b.X_WB = X_WS * Eigen::Translation3d(center_S);
  b.rgba = label == Label::kShelfBottom ? std::array<float, 4>{0.55f, 0.42f, 0.30f, 1.0f}
                                        : std::array<float, 4>{0.70f, 0.58f, 0.44f, 1.0f};
  return b;
}

// Box extents of each board in S (centre, size), so validation and drawing share one source.
struct Board {
  std::string name;
  Label label;
  Eigen::Vector3d center, size;
};

std::vector<Board> boards(const Shelf& s) {
  const double L = s.inner_length, D = s.depth, H = s.height, w = s.wall_thickness,
               b = s.bottom_thickness;
  const bool back = s.variant != ShelfVariant::kNoBackWall;
  const double outer_depth = D + (back ? w : 0.0);
  std::vector<Board> out;
  out.push_back(
      {"floor", Label::kShelfBottom, {0, outer_depth / 2, -b / 2}, {L + 2 * w, outer_depth, b}});
  out.push_back({"left_wall",
                 Label::kShelfWall,
                 {-(L + w) / 2, outer_depth / 2, H / 2},
                 {w, outer_depth, H}});
  if (s.variant != ShelfVariant::kCorner) {
    out.push_back({"right_wall",
                   Label::kShelfWall,
                   {(L + w) / 2, outer_depth / 2, H / 2},
                   {w, outer_depth, H}});
  }
  if (back) out.push_back({"back_wall", Label::kShelfWall, {0, D + w / 2, H / 2}, {L, w, H}});
  if (s.variant == ShelfVariant::kMiddleWall) {
    out.push_back({"middle_wall", Label::kShelfWall, {0, D / 2, H / 2}, {w, D, H}});
  }
  if (s.top_board)
    out.push_back({"top_board",
                   Label::kShelfWall,
                   {0, outer_depth / 2, H + w / 2},
                   {L + 2 * w, outer_depth, w}});
  return out;
}

}  // namespace

std::vector<Body> shelf_bodies(const Shelf& shelf) {
  std::vector<Body> out;
  const Eigen::Isometry3d X_WS = shelf.X_WS();
  for (const Board& b : boards(shelf))
    out.push_back(board(b.name, b.label, X_WS, b.center, b.size));
  return out;
}

Status object_body(const SceneObject& o, Body& out) {
  out = Body{};
  out.name = o.name;
  out.label = Label::kObject;
  out.X_WB = o.X_WO;
  out.rgba = {0.85f, 0.20f, 0.15f, 1.0f};
  switch (o.shape) {
    case ObjectShape::kCuboid:
      out.mesh = make_box_mesh(o.dimensions);
      break;
    case ObjectShape::kCylinder:
      out.mesh = make_cylinder_mesh(o.dimensions.x() / 2, o.dimensions.z());
      break;
    case ObjectShape::kMesh: {
      PIVOT_RETURN_IF_ERROR(load_mesh(o.mesh_path, out.mesh));
      for (auto& v : out.mesh.vertices) v = v.cwiseProduct(o.scale.cast<float>());
      break;
    }
  }
  return Status::ok();
}

bool boxes_overlap(const Eigen::Isometry3d& X_WA, const Eigen::Vector3d& size_a,
                   const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size_b, double tolerance) {
  // Separating-axis test over the 3 + 3 face normals and the 9 edge cross products.
  const Eigen::Matrix3d A = X_WA.linear(), B = X_WB.linear();
  const Eigen::Vector3d ha = size_a / 2, hb = size_b / 2,
                        d = X_WB.translation() - X_WA.translation();
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) axes.push_back(A.col(i)), axes.push_back(B.col(i));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d c = A.col(i).cross(B.col(j));
      if (c.norm() > 1e-9) axes.push_back(c.normalized());
    }
  }
  for (const Eigen::Vector3d& n : axes) {
    double ra = 0, rb = 0;
    for (int i = 0; i < 3; ++i)
      ra += ha[i] * std::abs(A.col(i).dot(n)), rb += hb[i] * std::abs(B.col(i).dot(n));
    if (std::abs(d.dot(n)) >= ra + rb - tolerance) return false;
  }
  return true;
}

// --- validation ---------------------------------------------------------------------------------

namespace {

using namespace internal;  // the limits in scene_limits.hpp

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Positive and at most `max` (the default: no bound beyond finiteness).
Status positive(double v, const std::string& field, double max = HUGE_VAL) {
  if (!std::isfinite(v)) return Status::error(field + " is not a finite number");
  if (v <= 0) return Status::error(field + " must be positive, got " + std::to_string(v));
  if (v > max)
    return Status::error(field + " is " + number(v) + ", more than the " + number(max) +
                         " a scene allows");
  return Status::ok();
}

Status within(double v, double lo, double hi, const std::string& field) {
  if (!std::isfinite(v)) return Status::error(field + " is not a finite number");
  if (v < lo || v > hi)
    return Status::error(field + " is " + number(v) + ", outside [" + number(lo) + ", " +
                         number(hi) + "]");
  return Status::ok();
}

Status near_origin(const Eigen::Vector3d& p, const std::string& field) {
  for (int k = 0; k < 3; ++k)
    PIVOT_RETURN_IF_ERROR(
        within(p[k], -kMaxPosition, kMaxPosition, field + "[" + std::to_string(k) + "]"));
  return Status::ok();
}

Status finite_pose(const Eigen::Isometry3d& X, const std::string& field) {
  if (!X.matrix().allFinite()) return Status::error(field + " is not finite");
  PIVOT_RETURN_IF_ERROR(near_origin(X.translation(), field + ".position"));
  const double err = (X.linear() * X.linear().transpose() - Eigen::Matrix3d::Identity()).norm();
  if (err > 1e-6)
    return Status::error(field + " is not a rotation (R Rᵀ differs from I by " +
                         std::to_string(err) + ")");
  return Status::ok();
}

// The box that bounds an object in its own frame (cylinders and meshes conservatively).
Status object_box(const SceneObject& o, Eigen::Isometry3d& X_WBox, Eigen::Vector3d& size) {
  X_WBox = o.X_WO;
  size = o.dimensions;
  if (o.shape != ObjectShape::kMesh) return Status::ok();
  Body b;
  PIVOT_RETURN_IF_ERROR(object_body(o, b));
  Eigen::Vector3d lo, hi;
  mesh_bounds(b.mesh, lo, hi);
  size = hi - lo;
  X_WBox = o.X_WO * Eigen::Translation3d((hi + lo) / 2);
  return Status::ok();
}

Status validate_object(const Scene& scene, std::size_t i) {
  const SceneObject& o = scene.objects[i];
  const std::string f = "objects[" + std::to_string(i) + "]";
  if (o.shape != ObjectShape::kMesh && !find_catalogue_entry(o.name)) {
    std::string names;
    for (const auto& e : object_catalogue())
      names += std::string(names.empty() ? "" : ", ") + e.name;
    return Status::error(f + ".name: unknown object \"" + o.name + "\" (the catalogue has " +
                         names + ")");
  }
  if (o.shape == ObjectShape::kMesh && o.mesh_path.empty())
    return Status::error(f + ".mesh: a mesh object needs a mesh file");
  for (int k = 0; k < 3; ++k) {
    if (o.shape != ObjectShape::kMesh)
      PIVOT_RETURN_IF_ERROR(
          positive(o.dimensions[k], f + ".dimensions[" + std::to_string(k) + "]", kMaxLength));
    PIVOT_RETURN_IF_ERROR(positive(o.scale[k], f + ".scale[" + std::to_string(k) + "]", kMaxScale));
  }
  PIVOT_RETURN_IF_ERROR(positive(o.mass, f + ".mass", kMaxMass));
  return finite_pose(o.X_WO, f + ".pose");
}

}  // namespace

Status validate_scene(const Scene& scene) {
  const Shelf& s = scene.shelf;
  PIVOT_RETURN_IF_ERROR(positive(s.inner_length, "shelf.inner_length", kMaxLength));
  PIVOT_RETURN_IF_ERROR(positive(s.depth, "shelf.depth", kMaxLength));
  PIVOT_RETURN_IF_ERROR(positive(s.height, "shelf.height", kMaxLength));
  PIVOT_RETURN_IF_ERROR(positive(s.wall_thickness, "shelf.wall_thickness", kMaxLength));
  PIVOT_RETURN_IF_ERROR(positive(s.bottom_thickness, "shelf.bottom_thickness", kMaxLength));
  if (!std::isfinite(s.yaw) || !s.offset.allFinite() || !s.nominal_position.allFinite()) {
    return Status::error("shelf.yaw_deg, shelf.offset or shelf.position is not finite");
  }
  PIVOT_RETURN_IF_ERROR(within(s.yaw, -4 * M_PI, 4 * M_PI, "shelf.yaw (rad)"));
  for (int k = 0; k < 2; ++k)
    PIVOT_RETURN_IF_ERROR(within(s.offset[k], -kMaxPosition, kMaxPosition,
                                 "shelf.offset[" + std::to_string(k) + "]"));
  PIVOT_RETURN_IF_ERROR(near_origin(s.nominal_position, "shelf.position"));
  if (scene.objects.size() > kMaxSceneObjects)
    return Status::error("the scene has " + std::to_string(scene.objects.size()) +
                         " objects; at most " + std::to_string(kMaxSceneObjects));
  if (scene.cameras.size() > kMaxSceneCameras)
    return Status::error("the scene has " + std::to_string(scene.cameras.size()) +
                         " cameras; at most " + std::to_string(kMaxSceneCameras));
  for (std::size_t i = 0; i < scene.robot.q.size(); ++i)
    PIVOT_RETURN_IF_ERROR(within(scene.robot.q[i], -kMaxJointValue, kMaxJointValue,
                                 "robot.q[" + std::to_string(i) + "]"));
  if (!scene.robot.urdf.empty())
    PIVOT_RETURN_IF_ERROR(finite_pose(scene.robot.X_WBase, "robot.base"));
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    PIVOT_RETURN_IF_ERROR(validate_object(scene, i));
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    const Camera& c = scene.cameras[i];
    const std::string f = "cameras[" + std::to_string(i) + "]";
    const CameraIntrinsics& k = c.intrinsics;
    if (k.width <= 0 || k.height <= 0) return Status::error(f + ": image size must be positive");
    if (k.width > kMaxImageSide || k.height > kMaxImageSide)
      return Status::error(f + ": image size " + std::to_string(k.width) + " x " +
                           std::to_string(k.height) + " is larger than " +
                           std::to_string(kMaxImageSide) + " pixels a side");
    if (c.name.empty() || c.name.size() > 64 ||
        std::any_of(c.name.begin(), c.name.end(), [](char ch) {
          return !std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-';
        }))
      return Status::error(f + ".name must be 1 to 64 letters, digits, '_' or '-'");
    for (std::size_t j = 0; j < i; ++j)
      if (scene.cameras[j].name == c.name)
        return Status::error(f + ".name \"" + c.name + "\" is also cameras[" + std::to_string(j) +
                             "]'s");
    PIVOT_RETURN_IF_ERROR(within(k.fx, kMinFocal, kMaxFocal, f + ".fx"));
    PIVOT_RETURN_IF_ERROR(within(k.fy, kMinFocal, kMaxFocal, f + ".fy"));
    // The principal point within an image's size of the image.
    PIVOT_RETURN_IF_ERROR(within(k.cx, -k.width, 2.0 * k.width, f + ".cx"));
    PIVOT_RETURN_IF_ERROR(within(k.cy, -k.height, 2.0 * k.height, f + ".cy"));
    PIVOT_RETURN_IF_ERROR(finite_pose(c.X_WCam, f + ".pose"));
  }
  // No object may intersect a board of the shelf or another object.
  const Eigen::Isometry3d X_WS = s.X_WS();
  constexpr double kTolerance = 0.0005;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    Eigen::Isometry3d X_WA;
    Eigen::Vector3d size_a;
    PIVOT_RETURN_IF_ERROR(object_box(scene.objects[i], X_WA, size_a));
    for (const Board& b : boards(s)) {
      if (boxes_overlap(X_WA, size_a, X_WS * Eigen::Translation3d(b.center), b.size, kTolerance)) {
        return Status::error("objects[" + std::to_string(i) + "] (" + scene.objects[i].name +
                             ") intersects the shelf's " + b.name);
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      Eigen::Isometry3d X_WB;
      Eigen::Vector3d size_b;
      PIVOT_RETURN_IF_ERROR(object_box(scene.objects[j], X_WB, size_b));
      if (boxes_overlap(X_WA, size_a, X_WB, size_b, kTolerance)) {
        return Status::error("objects[" + std::to_string(i) + "] intersects objects[" +
                             std::to_string(j) + "]");
      }
    }
  }
  return Status::ok();
}

// --- cameras ------------------------------------------------------------------------------------

std::vector<Camera> default_camera_rig(const Shelf& shelf, const CameraIntrinsics& k) {
  // In S: in front of the opening and above the walls' mid-height, all looking at the floor's
  // centre.
  const Eigen::Isometry3d X_WS = shelf.X_WS();
  const Eigen::Vector3d target = X_WS * Eigen::Vector3d(0, shelf.depth / 2, 0.03);
  const std::pair<const char*, Eigen::Vector3d> eyes[] = {{"front", {0.0, -0.25, 0.45}},
                                                          {"front_left", {-0.32, -0.20, 0.40}},
                                                          {"front_right", {0.32, -0.20, 0.40}}};
  std::vector<Camera> out;
  for (const auto& [name, eye_S] : eyes) out.push_back({name, k, look_at(X_WS * eye_S, target)});
  return out;
}

// --- sampling -----------------------------------------------------------------------------------

namespace {

struct Rng {
  std::mt19937_64 g;
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(g); }
  int index(std::size_t n) {
    return std::uniform_int_distribution<int>(0, static_cast<int>(n) - 1)(g);
  }
};

void sample_shelf(Rng& r, Shelf& s) {
  s.inner_length = r.uniform(0.45, 0.50);
  s.depth = r.uniform(0.18, 0.20);
  s.height = r.uniform(0.30, 0.33);
  s.wall_thickness = r.uniform(0.01, 0.02);
  s.bottom_thickness = 0.02;
  s.yaw = r.uniform(-10.0, 10.0) * M_PI / 180.0;
  s.offset = {r.uniform(-0.03, 0.03), r.uniform(-0.03, 0.03)};
  const ShelfVariant variants[] = {ShelfVariant::kBackWall, ShelfVariant::kNoBackWall,
                                   ShelfVariant::kMiddleWall, ShelfVariant::kCorner};
  s.variant = variants[r.index(4)];
}

// A stable resting orientation R_SO: which body axis points up, then a yaw about S z.
Eigen::Matrix3d resting_rotation(ObjectShape shape, int up_axis, double yaw) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (up_axis == 0)
    R = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // O x up
  if (up_axis == 1)
    R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();  // O y up
  (void)shape;
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
}

// Places one object of `dims` in the shelf; false when it does not fit this way.
bool place(Rng& r, const Shelf& s, Placement where, SceneObject& o) {
  const int up = o.shape == ObjectShape::kCylinder ? (r.uniform(0, 1) < 0.5 ? 2 : 0) : r.index(3);
  const bool aligned = where != Placement::kMiddle;
  const double yaw = aligned ? r.index(2) * M_PI / 2 + r.uniform(-3.0, 3.0) * M_PI / 180.0
                             : r.uniform(-M_PI, M_PI);
  const Eigen::Matrix3d R = resting_rotation(o.shape, up, yaw);
  // Half extents of the rotated box in S.
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) h += (R.col(k) * o.dimensions[k] / 2).cwiseAbs();
  if (2 * h.z() > s.height - 0.02) return false;
  // The free floor: one compartment of a middle-walled shelf.
  double x_lo = -s.inner_length / 2, x_hi = s.inner_length / 2;
  if (s.variant == ShelfVariant::kMiddleWall) {
    if (r.uniform(0, 1) < 0.5)
      x_hi = -s.wall_thickness / 2;
    else
      x_lo = s.wall_thickness / 2;
  }
  const double y_lo = 0.0, y_hi = s.depth;
  if (2 * h.x() > x_hi - x_lo - 0.025 || 2 * h.y() > y_hi - y_lo - 0.025) return false;
  const bool has_back = s.variant != ShelfVariant::kNoBackWall;
  const bool has_right = s.variant != ShelfVariant::kCorner;
  const double gap = r.uniform(0.002, 0.01);
  double x = r.uniform(x_lo + h.x() + gap, x_hi - h.x() - gap),
         y = r.uniform(y_lo + h.y() + 0.01, y_hi - h.y() - gap);
  const bool left = !has_right || r.uniform(0, 1) < 0.5;
  if (where == Placement::kNearWall || where == Placement::kCorner) {
    const int wall = where == Placement::kCorner ? 0 : r.index(has_back ? 3 : 2);
    if (wall == 2)
      y = y_hi - h.y() - gap;
    else
      x = left ? x_lo + h.x() + gap : x_hi - h.x() - gap;
    if (where == Placement::kCorner && has_back) y = y_hi - h.y() - gap;
  } else {
    const double m = 0.03;  // keep clear of every wall
    if (x_hi - x_lo - 2 * (h.x() + m) <= 0 || y_hi - y_lo - 2 * (h.y() + m) <= 0) return false;
    x = r.uniform(x_lo + h.x() + m, x_hi - h.x() - m);
    y = r.uniform(y_lo + h.y() + m, y_hi - h.y() - m);
  }
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.linear() = R;
  X_SO.translation() = Eigen::Vector3d(x, y, h.z());
  o.X_WO = s.X_WS() * X_SO;
  return true;
}

}  // namespace

Status sample_scene(std::uint64_t seed, const SamplerOptions& opt, Scene& out) {
  out = Scene{};
  out.seed = seed;
  Rng r{std::mt19937_64(seed)};
  if (opt.random_shelf) sample_shelf(r, out.shelf);
  std::vector<const CatalogueEntry*> pool;
  for (const auto& name : opt.objects) {
    const CatalogueEntry* e = find_catalogue_entry(name);
    if (!e) return Status::error("sampler: unknown object \"" + name + "\"");
    pool.push_back(e);
  }
  if (pool.empty())
    for (const auto& e : object_catalogue()) pool.push_back(&e);
  if (opt.placements.empty()) return Status::error("sampler: no placements to choose from");
  if (!(opt.scale_min > 0) || !(opt.scale_max >= opt.scale_min))
    return Status::error("sampler: need 0 < scale_min <= scale_max");
  // Draw until an object fits (large scaled objects do not fit every shelf in every pose).
  for (int attempt = 0; attempt < 200; ++attempt) {
    const CatalogueEntry& e = *pool[r.index(pool.size())];
    SceneObject o;
    o.name = e.name;
    o.shape = e.shape;
    o.scale = {r.uniform(opt.scale_min, opt.scale_max), r.uniform(opt.scale_min, opt.scale_max),
               r.uniform(opt.scale_min, opt.scale_max)};
    if (e.shape == ObjectShape::kCylinder) o.scale.y() = o.scale.x();  // keep it round
    o.dimensions = e.dimensions.cwiseProduct(o.scale);
    o.mass = e.mass * o.scale.prod();
    if (!place(r, out.shelf, opt.placements[r.index(opt.placements.size())], o)) continue;
    out.objects.push_back(o);
    break;
  }
  if (out.objects.empty()) return Status::error("sampler: no object fitted the shelf in 200 draws");
  if (opt.with_robot) {
    out.robot.urdf = "panda.urdf";
    out.robot.q = {0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4};
    out.robot.X_WBase = Eigen::Isometry3d(Eigen::Translation3d(0.0, -0.25, 0.0));
  }
  out.cameras = default_camera_rig(out.shelf);
  return validate_scene(out);
}

}  // namespace pivot::sim
