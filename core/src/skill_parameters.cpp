// HFVC skill parameters (paper appendix B.1): subgoal poses, contact points and their product.
#include "pivot/skill_parameters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

namespace pivot {
namespace {

constexpr double kUnitTolerance = 1e-6;  // |‖n‖ - 1| accepted for a plane normal
constexpr double kCos45 = 0.7071067811865476;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFirstRotateSlot = 12;

std::string text(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// The primitive at one pose, in the terms the geometry below needs.
struct Shape {
  PrimitiveType type = PrimitiveType::kCuboid;
  Eigen::Matrix3d R_WO = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WO = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // cuboid: half sizes along O x, y, z
  double radius = 0.0;                             // cylinder: mean of the two diameters / 2
  double half_height = 0.0;                        // cylinder: along O z
  double max_dimension = 0.0;                      // patches are extended by this much
};

Shape make_shape(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO) {
  Shape s;
  s.type = primitive.type;
  s.R_WO = X_WO.linear();
  s.p_WO = X_WO.translation();
  s.half = 0.5 * primitive.dimensions;
  s.radius = 0.25 * (primitive.dimensions.x() + primitive.dimensions.y());
  s.half_height = 0.5 * primitive.dimensions.z();
  s.max_dimension = primitive.dimensions.maxCoeff();
  return s;
}

Eigen::Isometry3d pose(const Shape& s) {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = s.R_WO;
  X_WO.translation() = s.p_WO;
  return X_WO;
}

// The point of the shape furthest along unit direction u, exactly (where an edge or face is
// extreme, its middle).
Eigen::Vector3d support_point(const Shape& s, const Eigen::Vector3d& u) {
  Eigen::Vector3d p = s.p_WO;
  if (s.type == PrimitiveType::kCuboid) {
    for (int i = 0; i < 3; ++i) {
      const double k = s.R_WO.col(i).dot(u);
      if (k != 0.0) p += (k > 0.0 ? s.half(i) : -s.half(i)) * s.R_WO.col(i);
    }
    return p;
  }
  const Eigen::Vector3d a = s.R_WO.col(2);
  const double k = a.dot(u);
  if (k != 0.0) p += (k > 0.0 ? s.half_height : -s.half_height) * a;
  const Eigen::Vector3d radial = u - k * a;
  const double n = radial.norm();
  if (n > 1e-12) p += (s.radius / n) * radial;
  return p;
}

// Width of the shape's projection on unit direction d.
double extent_along(const Shape& s, const Eigen::Vector3d& d) {
  if (s.type == PrimitiveType::kCuboid) {
    double w = 0.0;
    for (int i = 0; i < 3; ++i) w += 2.0 * s.half(i) * std::abs(d.dot(s.R_WO.col(i)));
    return w;
  }
  const double c = d.dot(s.R_WO.col(2));
  return 2.0 * s.half_height * std::abs(c) + 2.0 * s.radius * std::sqrt(std::max(0.0, 1.0 - c * c));
}

std::array<Eigen::Vector3d, 8> corners(const Shape& s) {
  std::array<Eigen::Vector3d, 8> out;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    out[i] = s.p_WO + s.R_WO * sign.cwiseProduct(s.half);
  }
  return out;
}

// Whether p_W projects inside the plane's patch grown by `margin` on every side.
bool over_patch(const EnvironmentPlane& plane, const Eigen::Vector3d& p_W, double margin) {
  const Eigen::Vector3d d = p_W - plane.centre_W;
  return std::abs(d.dot(plane.axis_u_W)) <= plane.half_size(0) + margin &&
         std::abs(d.dot(plane.axis_v_W)) <= plane.half_size(1) + margin;
}

// Distance of p_W's projection outside the plane's (unextended) patch; 0 inside.
double outside_patch(const EnvironmentPlane& plane, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d d = p_W - plane.centre_W;
  const double du = std::max(0.0, std::abs(d.dot(plane.axis_u_W)) - plane.half_size(0));
  const double dv = std::max(0.0, std::abs(d.dot(plane.axis_v_W)) - plane.half_size(1));
  return std::hypot(du, dv);
}

// Largest depth below the plane of the shape's extremes that lie over its (extended) patch;
// nothing when none does. Negative: the clearance.
std::optional<double> plane_depth(const Shape& s, const EnvironmentPlane& plane) {
  std::optional<double> depth;
  const auto consider = [&](const Eigen::Vector3d& p_W) {
    if (!over_patch(plane, p_W, s.max_dimension)) return;
    const double d = plane.offset - plane.normal_W.dot(p_W);
    depth = depth ? std::max(*depth, d) : d;
  };
  if (s.type == PrimitiveType::kCuboid) {
    for (const Eigen::Vector3d& p_W : corners(s)) consider(p_W);
  } else {
    consider(support_point(s, -plane.normal_W));
  }
  return depth;
}

// A divider is a slab between two opposite faces: the shape penetrates it by the overlap of its
// extent along the face's normal with the slab (a point behind one face but beyond the other is on
// the divider's far side, free). Nothing when the face has no opposite or the shape is not over it.
std::optional<double> divider_depth(const Shape& s, const EnvironmentPlane& face,
                                    std::span<const EnvironmentPlane> planes) {
  const Eigen::Vector3d& n = face.normal_W;
  for (const EnvironmentPlane& other : planes) {
    if (other.role != PlaneRole::kMiddleWall || other.normal_W.dot(n) > -0.9) continue;
    if (!plane_depth(s, face)) return std::nullopt;  // not over the patch
    const double lo = n.dot(support_point(s, -n)), hi = n.dot(support_point(s, n));
    const double slab_lo = -other.offset, slab_hi = face.offset;  // along n
    return std::min(hi, slab_hi) - std::max(lo, slab_lo);
  }
  return std::nullopt;
}

double penetration(const Shape& s, std::span<const EnvironmentPlane> planes) {
  double worst = -kInf;
  double outside_floor = kInf;  // the centre must be over some floor patch
  for (const EnvironmentPlane& plane : planes) {
    if (plane.role == PlaneRole::kMiddleWall) {
      if (const std::optional<double> d = divider_depth(s, plane, planes))
        worst = std::max(worst, *d);
      continue;
    }
    if (const std::optional<double> d = plane_depth(s, plane)) worst = std::max(worst, *d);
    if (plane.role == PlaneRole::kFloor)
      outside_floor = std::min(outside_floor, outside_patch(plane, s.p_WO));
  }
  if (outside_floor > 0.0 && outside_floor < kInf) worst = std::max(worst, outside_floor);
  return worst;
}

const EnvironmentPlane* find_floor(std::span<const EnvironmentPlane> planes) {
  for (const EnvironmentPlane& plane : planes)
    if (plane.role == PlaneRole::kFloor) return &plane;
  return nullptr;
}

logs::Status check_dimensions(const ObjectPrimitive& primitive) {
  if (!primitive.dimensions.allFinite())
    return logs::Status::error("primitive.dimensions is not finite: " + text(primitive.dimensions));
  if ((primitive.dimensions.array() <= 0.0).any())
    return logs::Status::error("primitive.dimensions must be positive, got " +
                               text(primitive.dimensions));
  return logs::Status::ok();
}

logs::Status check_primitive(const ObjectPrimitive& primitive) {
  PIVOT_RETURN_IF_ERROR(check_dimensions(primitive));
  if (!primitive.X_WO.matrix().allFinite())
    return logs::Status::error("primitive.X_WO is not finite");
  const Eigen::Matrix3d R = primitive.X_WO.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > kUnitTolerance ||
      R.determinant() < 0.0)
    return logs::Status::error("primitive.X_WO rotation is not a proper orthonormal matrix");
  return logs::Status::ok();
}

logs::Status check_options(const ParameterOptions& options) {
  if (!std::isfinite(options.planar_rotation))
    return logs::Status::error("options.planar_rotation is not finite");
  if (!std::isfinite(options.intersection_tolerance) || options.intersection_tolerance < 0.0)
    return logs::Status::error("options.intersection_tolerance must be finite and >= 0");
  return logs::Status::ok();
}

logs::Status check_plane(const EnvironmentPlane& plane, size_t i) {
  const std::string name = "planes[" + std::to_string(i) + "]";
  if (!plane.normal_W.allFinite()) return logs::Status::error(name + ".normal_W is not finite");
  if (!std::isfinite(plane.offset)) return logs::Status::error(name + ".offset is not finite");
  if (std::abs(plane.normal_W.norm() - 1.0) > kUnitTolerance)
    return logs::Status::error(name + ".normal_W is not a unit vector: " + text(plane.normal_W));
  return logs::Status::ok();
}

// v's component orthogonal to unit z, normalised; nothing when (nearly) parallel or not finite.
std::optional<Eigen::Vector3d> horizontal(const Eigen::Vector3d& v, const Eigen::Vector3d& z) {
  const Eigen::Vector3d w = v - v.dot(z) * z;
  const double n = w.norm();
  if (!std::isfinite(n) || n < 1e-6) return std::nullopt;
  return Eigen::Vector3d(w / n);
}

// The 4 translations along ±x_S, ±y_S by the extent there, each with 3 planar rotations.
void add_translations(const Shape& start, const EnvironmentAxes& axes,
                      const ParameterOptions& options, std::vector<Subgoal>& out) {
  const std::array<Eigen::Vector3d, 4> directions = {axes.x_W, -axes.x_W, axes.y_W, -axes.y_W};
  const std::array<double, 3> rotations = {-options.planar_rotation, 0.0, options.planar_rotation};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d t_W = extent_along(start, directions[i]) * directions[i];
    for (int j = 0; j < 3; ++j) {
      Subgoal g;
      g.kind = SubgoalKind::kTranslate;
      g.translation_W = t_W;
      g.planar_rotation = rotations[j];
      g.X_WO.linear() = Eigen::AngleAxisd(rotations[j], axes.z_W).toRotationMatrix() * start.R_WO;
      g.X_WO.translation() = start.p_WO + t_W;
      g.slot = 3 * i + j;
      out.push_back(g);
    }
  }
}

// The horizontal axes to tip about: a cuboid's two most horizontal principal axes (in O order,
// projected onto the floor plane); x_S, y_S for a standing cylinder; for a lying one the
// horizontal axis across its symmetry axis. Returns how many.
int tip_axes(const Shape& s, const EnvironmentAxes& axes, std::array<Eigen::Vector3d, 2>& out) {
  const Eigen::Vector3d& z = axes.z_W;
  if (s.type == PrimitiveType::kCuboid) {
    int vertical = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(s.R_WO.col(i).dot(z)) > std::abs(s.R_WO.col(vertical).dot(z))) vertical = i;
    int n = 0;
    for (int i = 0; i < 3; ++i)
      if (i != vertical) out[n++] = horizontal(s.R_WO.col(i), z).value_or(axes.x_W);
    return 2;
  }
  const Eigen::Vector3d a = s.R_WO.col(2);
  if (std::abs(a.dot(z)) >= kCos45) {
    out = {axes.x_W, axes.y_W};
    return 2;
  }
  out[0] = z.cross(a).normalized();
  return 1;
}

// Moves a tipped shape back along -d until no wall it moved into (one facing d) is penetrated.
bool push_back_from_walls(Shape& s, const Eigen::Vector3d& d,
                          std::span<const EnvironmentPlane> planes) {
  double shift = 0.0;
  for (const EnvironmentPlane& plane : planes) {
    if (plane.role == PlaneRole::kFloor) continue;
    const double facing = -plane.normal_W.dot(d);  // how much moving along -d leaves the wall
    if (facing < 0.1) continue;
    const std::optional<double> depth = plane.role == PlaneRole::kMiddleWall
                                            ? divider_depth(s, plane, planes)
                                            : plane_depth(s, plane);
    if (depth && *depth > 0.0) shift = std::max(shift, *depth / facing);
  }
  if (shift <= 0.0) return false;
  s.p_WO -= shift * d;
  return true;
}

// Moves the shape along the floor normal so that its lowest point lies on the floor plane.
void rest_on_floor(Shape& s, const EnvironmentPlane& floor) {
  const Eigen::Vector3d p_low = support_point(s, -floor.normal_W);
  s.p_WO += (floor.offset - floor.normal_W.dot(p_low)) * floor.normal_W;
}

// A 90° tip about horizontal `axis`: rigid rotation about the support point on the side the
// top moves to, then flush against a wall in the way, then resting on the floor.
Subgoal tip(const Shape& start, const Eigen::Vector3d& axis, double angle, int slot,
            const EnvironmentAxes& axes, std::span<const EnvironmentPlane> planes,
            const EnvironmentPlane& floor) {
  const Eigen::Vector3d d = (angle > 0.0 ? 1.0 : -1.0) * axis.cross(axes.z_W);
  const Eigen::Vector3d p_W_pivot = support_point(start, (d - axes.z_W).normalized());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  Shape tipped = start;
  tipped.R_WO = R * start.R_WO;
  tipped.p_WO = p_W_pivot + R * (start.p_WO - p_W_pivot);
  Subgoal g;
  g.kind = SubgoalKind::kRotate90;
  g.against_wall = push_back_from_walls(tipped, d, planes);
  rest_on_floor(tipped, floor);
  g.X_WO = pose(tipped);
  g.axis_W = axis;
  g.angle = angle;
  g.slot = slot;
  return g;
}

void add_rotations(const Shape& start, const EnvironmentAxes& axes,
                   std::span<const EnvironmentPlane> planes, std::vector<Subgoal>& out) {
  std::array<Eigen::Vector3d, 2> axis_W;
  const int n = tip_axes(start, axes, axis_W);
  const EnvironmentPlane& floor = *find_floor(planes);
  for (int i = 0; i < n; ++i) {
    out.push_back(tip(start, axis_W[i], M_PI / 2, kFirstRotateSlot + 2 * i, axes, planes, floor));
    out.push_back(
        tip(start, axis_W[i], -M_PI / 2, kFirstRotateSlot + 2 * i + 1, axes, planes, floor));
  }
}

// The appendix's verbs (D.2): translations are pushes when the contact normal is closer to the
// motion than 45°, slides when it is more orthogonal; a planar rotation in the same stable pose
// is a pivot, a neighbouring stable pose a topple.
MotionType motion_type(const Subgoal& g, const Eigen::Vector3d& n_W) {
  if (g.kind == SubgoalKind::kRotate90) return MotionType::kTopple;
  if (g.planar_rotation != 0.0) return MotionType::kPivot;
  const double c = std::abs(n_W.dot(g.translation_W.normalized()));
  return c >= std::sqrt(0.5) ? MotionType::kPush : MotionType::kSlide;
}

ContactSide contact_side(const Eigen::Vector3d& n_W, const EnvironmentAxes& axes) {
  if (n_W.dot(axes.z_W) > 0.7) return ContactSide::kTop;
  if (-n_W.dot(axes.y_W) > 0.7) return ContactSide::kFront;
  return ContactSide::kSide;
}

void cuboid_contacts(const Eigen::Vector3d& dims, std::vector<RobotContactPoint>& out) {
  for (int face = 0; face < 6; ++face) {
    const int k = face / 2, u = (k + 1) % 3, v = (k + 2) % 3;
    const double sign = face % 2 == 0 ? 1.0 : -1.0;
    for (int i = 0; i < 4; ++i) {
      RobotContactPoint c;
      c.face = face;
      c.n_O = sign * Eigen::Vector3d::Unit(k);
      c.p_OC(k) = sign * 0.5 * dims(k);
      c.p_OC(u) = ((i & 1) ? 0.25 : -0.25) * dims(u);
      c.p_OC(v) = ((i & 2) ? 0.25 : -0.25) * dims(v);
      out.push_back(c);
    }
  }
}

void cylinder_contacts(const Eigen::Vector3d& dims, std::vector<RobotContactPoint>& out) {
  const double r = 0.25 * (dims.x() + dims.y()), h = dims.z();
  // Side: 8 directions × the centres of 4 equal height bands.
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d n(std::cos(k * M_PI / 4), std::sin(k * M_PI / 4), 0.0);
    for (int j = 0; j < 4; ++j) {
      RobotContactPoint c;
      c.face = 0;
      c.n_O = n;
      c.p_OC = r * n + ((2 * j - 3) * h / 8) * Eigen::Vector3d::UnitZ();
      out.push_back(c);
    }
  }
  // Caps: the centre and 6 points at half the radius.
  for (int face = 1; face <= 2; ++face) {
    const double sign = face == 1 ? 1.0 : -1.0;
    for (int k = -1; k < 6; ++k) {
      RobotContactPoint c;
      c.face = face;
      c.n_O = sign * Eigen::Vector3d::UnitZ();
      c.p_OC = sign * 0.5 * h * Eigen::Vector3d::UnitZ();
      if (k >= 0)
        c.p_OC += 0.5 * r * Eigen::Vector3d(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3), 0);
      out.push_back(c);
    }
  }
}

}  // namespace

logs::Status environment_axes(std::span<const EnvironmentPlane> planes, EnvironmentAxes& out) {
  out = EnvironmentAxes{};
  const EnvironmentPlane *floor = nullptr, *left = nullptr, *right = nullptr, *back = nullptr;
  for (size_t i = 0; i < planes.size(); ++i) {
    PIVOT_RETURN_IF_ERROR(check_plane(planes[i], i));
    // The first plane of each role; dividers do not orient the shelf.
    const PlaneRole role = planes[i].role;
    const EnvironmentPlane** slot = role == PlaneRole::kFloor       ? &floor
                                    : role == PlaneRole::kLeftWall  ? &left
                                    : role == PlaneRole::kRightWall ? &right
                                    : role == PlaneRole::kBackWall  ? &back
                                                                    : nullptr;
    if (slot && !*slot) *slot = &planes[i];
  }
  if (!floor) return logs::Status::error("planes: no floor plane (PlaneRole::kFloor)");
  if (!floor->centre_W.allFinite())
    return logs::Status::error("floor plane centre_W is not finite");
  const Eigen::Vector3d z = floor->normal_W;
  // x from the side walls (left to right), else along the back wall, else the floor's own axis.
  std::optional<Eigen::Vector3d> x;
  if (left || right) {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    x = horizontal((left ? left->normal_W : zero) - (right ? right->normal_W : zero), z);
  }
  if (!x && back) x = horizontal(z.cross(back->normal_W), z);
  if (!x) x = horizontal(floor->axis_u_W, z);
  if (!x) x = horizontal(Eigen::Vector3d::UnitX(), z);
  if (!x) x = horizontal(Eigen::Vector3d::UnitY(), z);
  out.z_W = z;
  out.x_W = *x;
  out.y_W = z.cross(*x);
  out.p_W_floor = floor->centre_W;
  return logs::Status::ok();
}

double environment_penetration(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO,
                               std::span<const EnvironmentPlane> planes) {
  // Unusable input intersects everything (so that it is filtered out).
  if (!primitive.dimensions.allFinite() || !X_WO.matrix().allFinite()) return kInf;
  return penetration(make_shape(primitive, X_WO), planes);
}

int stable_pose(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO,
                const Eigen::Vector3d& z_W) {
  const Eigen::Vector3d z_O = X_WO.linear().transpose() * z_W;  // up, in O
  if (primitive.type == PrimitiveType::kCylinder)
    return std::abs(z_O.z()) >= kCos45 * z_O.norm() ? 0 : 1;
  int k = 0;
  z_O.cwiseAbs().maxCoeff(&k);
  return 2 * k + (z_O(k) > 0.0 ? 0 : 1);
}

logs::Status generate_subgoals(const ObjectPrimitive& primitive,
                               std::span<const EnvironmentPlane> planes,
                               const ParameterOptions& options, std::vector<Subgoal>& out) {
  out.clear();
  PIVOT_RETURN_IF_ERROR(check_primitive(primitive));
  PIVOT_RETURN_IF_ERROR(check_options(options));
  EnvironmentAxes axes;
  PIVOT_RETURN_IF_ERROR(environment_axes(planes, axes));
  const Shape start = make_shape(primitive, primitive.X_WO);
  add_translations(start, axes, options, out);
  add_rotations(start, axes, planes, out);
  // Keep the subgoals that do not intersect the environment.
  std::erase_if(out, [&](const Subgoal& g) {
    return !(penetration(make_shape(primitive, g.X_WO), planes) <= options.intersection_tolerance);
  });
  return logs::Status::ok();
}

logs::Status generate_contact_points(const ObjectPrimitive& primitive,
                                     std::vector<RobotContactPoint>& out) {
  out.clear();
  PIVOT_RETURN_IF_ERROR(check_dimensions(primitive));
  if (primitive.type == PrimitiveType::kCuboid) {
    cuboid_contacts(primitive.dimensions, out);
  } else {
    cylinder_contacts(primitive.dimensions, out);
  }
  return logs::Status::ok();
}

logs::Status parameters_for_subgoals(const ObjectPrimitive& primitive,
                                     std::span<const EnvironmentPlane> planes,
                                     std::span<const Subgoal> subgoals,
                                     std::vector<HfvcParameter>& out) {
  out.clear();
  std::vector<RobotContactPoint> contacts;
  PIVOT_RETURN_IF_ERROR(generate_contact_points(primitive, contacts));
  EnvironmentAxes axes;
  PIVOT_RETURN_IF_ERROR(environment_axes(planes, axes));
  const Shape start = make_shape(primitive, primitive.X_WO);
  out.reserve(subgoals.size() * contacts.size());
  for (size_t i = 0; i < subgoals.size(); ++i) {
    for (size_t j = 0; j < contacts.size(); ++j) {
      HfvcParameter p;
      p.subgoal = subgoals[i];
      p.contact = contacts[j];
      p.subgoal_index = static_cast<int>(i);
      p.contact_index = static_cast<int>(j);
      p.side = contact_side(start.R_WO * contacts[j].n_O, axes);
      p.motion = motion_type(subgoals[i], start.R_WO * contacts[j].n_O);
      out.push_back(p);
    }
  }
  return logs::Status::ok();
}

logs::Status generate_parameters(const ObjectPrimitive& primitive,
                                 std::span<const EnvironmentPlane> planes,
                                 const ParameterOptions& options, std::vector<HfvcParameter>& out) {
  out.clear();
  std::vector<Subgoal> subgoals;
  PIVOT_RETURN_IF_ERROR(generate_subgoals(primitive, planes, options, subgoals));
  return parameters_for_subgoals(primitive, planes, subgoals, out);
}

bool goal_subgoal(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO_goal,
                  std::span<const EnvironmentPlane> planes, const ParameterOptions& options,
                  const GoalSubgoalOptions& goal_options, Subgoal& out) {
  EnvironmentAxes axes;
  if (!check_primitive(primitive).is_ok() || !environment_axes(planes, axes).is_ok()) return false;
  if (!X_WO_goal.matrix().allFinite()) return false;
  const Eigen::Matrix3d& R_start = primitive.X_WO.linear();
  // The same stable pose over the primitive's symmetries: a cuboid's up axis either way round (a
  // goal frame turned by π about a horizontal axis is the same box), a cylinder standing or lying.
  const int a = stable_pose(primitive, primitive.X_WO, axes.z_W),
            b = stable_pose(primitive, X_WO_goal, axes.z_W);
  if (primitive.type == PrimitiveType::kCuboid ? a / 2 != b / 2 : a != b) return false;
  // The planar rotation to the goal's symmetric equivalent nearest the start.
  double best = 4.0;
  const Eigen::Vector3d z = axes.z_W;
  const auto yaw_of = [&](const Eigen::Matrix3d& R_rel) {
    // The rotation about z_W closest to R_rel, and how far R_rel is from it.
    const Eigen::Vector3d x = axes.x_W, y = axes.y_W;
    const Eigen::Vector3d rx = R_rel * x;
    return std::atan2(rx.dot(y), rx.dot(x));
  };
  if (primitive.type == PrimitiveType::kCylinder) {
    const Eigen::Vector3d a0 = R_start.col(2), a1 = X_WO_goal.linear().col(2);
    const Eigen::Vector3d h0 = a0 - a0.dot(z) * z, h1 = a1 - a1.dot(z) * z;
    best = 0;
    if (h0.norm() > 0.5 && h1.norm() > 0.5) {  // lying: turn the axis, either way round
      double yaw = std::atan2(h0.cross(h1).dot(z), h0.dot(h1));
      if (yaw > M_PI / 2) yaw -= M_PI;
      if (yaw < -M_PI / 2) yaw += M_PI;
      best = yaw;
    }
  } else {
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                     Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)}) {
      const Eigen::Matrix3d R_rel = X_WO_goal.linear() * d.asDiagonal() * R_start.transpose();
      const double yaw = yaw_of(R_rel);
      const Eigen::Matrix3d R_yaw = Eigen::AngleAxisd(yaw, z).toRotationMatrix();
      if (Eigen::AngleAxisd(R_yaw.transpose() * R_rel).angle() > 0.35) continue;  // not about z
      if (std::abs(yaw) < std::abs(best)) best = yaw;
    }
    if (best > 3.5) return false;
  }
  if (std::abs(best) > goal_options.max_rotation) return false;
  // A goal farther than max_distance: the subgoal goes that far towards it, turning in proportion.
  Eigen::Vector3d t = X_WO_goal.translation() - primitive.X_WO.translation();
  t -= t.dot(z) * z;  // along the floor
  const double distance = t.norm();
  if (distance + std::abs(best) < 1e-3) return false;
  if (distance > goal_options.max_distance) {
    best *= goal_options.max_distance / distance;
    t *= goal_options.max_distance / distance;
  }
  Subgoal g;
  g.kind = SubgoalKind::kTranslate;
  g.X_WO.linear() = Eigen::AngleAxisd(best, z).toRotationMatrix() * R_start;
  g.translation_W = t;
  g.X_WO.translation() = primitive.X_WO.translation() + t;
  g.planar_rotation = best;
  g.slot = kGoalSubgoalSlot;
  if (!(penetration(make_shape(primitive, g.X_WO), planes) <= options.intersection_tolerance))
    return false;
  out = g;
  return true;
}

namespace {

// The least turn between two orientations of the primitive over its symmetries (a cuboid's half
// turns about its axes; a cylinder's turns about its axis and end over end).
double turn_over_symmetries(const ObjectPrimitive& primitive, const Eigen::Matrix3d& R_WA,
                            const Eigen::Matrix3d& R_WB) {
  if (primitive.type == PrimitiveType::kCylinder)
    return std::acos(std::clamp(std::abs(R_WA.col(2).dot(R_WB.col(2))), 0.0, 1.0));
  const Eigen::Matrix3d R_AB = R_WA.transpose() * R_WB;
  double best = M_PI;
  for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                   Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)})
    best = std::min(best, std::abs(Eigen::AngleAxisd(R_AB * d.asDiagonal()).angle()));
  return best;
}

}  // namespace

std::vector<PreTopplePose> pre_topple_poses(const ObjectPrimitive& primitive,
                                            const Eigen::Isometry3d& X_WO_goal,
                                            std::span<const EnvironmentPlane> planes,
                                            const ParameterOptions& options) {
  std::vector<PreTopplePose> out;
  EnvironmentAxes axes;
  if (!check_primitive(primitive).is_ok() || !environment_axes(planes, axes).is_ok() ||
      !X_WO_goal.matrix().allFinite())
    return out;
  const int now = stable_pose(primitive, primitive.X_WO, axes.z_W);
  const auto same_pose = [&](const Eigen::Isometry3d& X) {
    const int k = stable_pose(primitive, X, axes.z_W);
    return primitive.type == PrimitiveType::kCuboid ? k / 2 == now / 2 : k == now;
  };
  if (same_pose(X_WO_goal)) return out;
  const EnvironmentPlane& floor = *find_floor(planes);
  const Shape goal = make_shape(primitive, X_WO_goal);
  std::array<Eigen::Vector3d, 2> axis_W;
  const int n = tip_axes(goal, axes, axis_W);
  for (int i = 0; i < n; ++i)
    for (const double angle : {M_PI / 2, -M_PI / 2}) {
      const Subgoal back = tip(goal, axis_W[i], angle, 0, axes, planes, floor);
      if (back.against_wall || !same_pose(back.X_WO)) continue;
      if (!(penetration(make_shape(primitive, back.X_WO), planes) <=
            options.intersection_tolerance))
        continue;
      // The tip from there, as B.1 makes it, must come back onto the goal.
      const Subgoal forth =
          tip(make_shape(primitive, back.X_WO), axis_W[i], -angle, 0, axes, planes, floor);
      if ((forth.X_WO.translation() - X_WO_goal.translation()).norm() > 1e-3 ||
          Eigen::AngleAxisd(forth.X_WO.linear().transpose() * X_WO_goal.linear()).angle() >
              0.5 * M_PI / 180)
        continue;
      out.push_back({back.X_WO, axis_W[i], -angle});
    }
  return out;
}

void goal_topple_subgoals(const ObjectPrimitive& primitive, const Eigen::Isometry3d& X_WO_goal,
                          std::span<const EnvironmentPlane> planes, const ParameterOptions& options,
                          const GoalSubgoalOptions& goal_options, std::vector<Subgoal>& out,
                          double near_position, double near_rotation) {
  const std::vector<PreTopplePose> before = pre_topple_poses(primitive, X_WO_goal, planes, options);
  if (before.empty()) return;
  EnvironmentAxes axes;
  if (!environment_axes(planes, axes).is_ok()) return;
  const EnvironmentPlane& floor = *find_floor(planes);
  const Shape here = make_shape(primitive, primitive.X_WO);
  for (size_t i = 0; i < before.size() && i < 4; ++i) {
    const PreTopplePose& p = before[i];
    if ((primitive.X_WO.translation() - p.X_WO.translation()).norm() <= near_position &&
        turn_over_symmetries(primitive, primitive.X_WO.linear(), p.X_WO.linear()) <=
            near_rotation) {
      // There already: the tip from here about the object's own edge nearest the pre-topple one
      // (a standing cylinder tips about any horizontal axis: the pre-topple pose's).
      Eigen::Vector3d axis = p.axis_W;
      double angle = p.angle;
      std::array<Eigen::Vector3d, 2> own;
      const int n = tip_axes(here, axes, own);
      const bool standing_cylinder = primitive.type == PrimitiveType::kCylinder && n == 2;
      if (!standing_cylinder) {
        int best = 0;
        for (int k = 1; k < n; ++k)
          if (std::abs(own[k].dot(p.axis_W)) > std::abs(own[best].dot(p.axis_W))) best = k;
        axis = own[best];
        if (axis.dot(p.axis_W) < 0) angle = -angle;
      }
      Subgoal g = tip(here, axis, angle, kGoalToppleSlot, axes, planes, floor);
      if (penetration(make_shape(primitive, g.X_WO), planes) <= options.intersection_tolerance)
        out.push_back(g);
      continue;
    }
    Subgoal g;
    if (!goal_subgoal(primitive, p.X_WO, planes, options, goal_options, g)) continue;
    g.slot = kFirstGoalApproachSlot + static_cast<int>(i);
    out.push_back(g);
  }
}

double primitive_half_extent(const ObjectPrimitive& primitive, const Eigen::Vector3d& direction_W) {
  const Eigen::Vector3d u = primitive.X_WO.linear().transpose() * direction_W.normalized();  // in O
  const Eigen::Vector3d& d = primitive.dimensions;
  if (primitive.type == PrimitiveType::kCylinder) {
    const double a = std::min(1.0, std::abs(u.z()));
    return 0.5 * d.z() * a + 0.5 * d.x() * std::sqrt(std::max(0.0, 1 - a * a));
  }
  return 0.5 * (d.x() * std::abs(u.x()) + d.y() * std::abs(u.y()) + d.z() * std::abs(u.z()));
}

std::string parameter_type_name(const HfvcParameter& parameter) {
  const char* side = parameter.side == ContactSide::kFront ? "front"
                     : parameter.side == ContactSide::kTop ? "top"
                                                           : "side";
  const char* motion = parameter.motion == MotionType::kSlide   ? "slide"
                       : parameter.motion == MotionType::kPush  ? "push"
                       : parameter.motion == MotionType::kPivot ? "pivot"
                                                                : "topple";
  return std::string(side) + "-" + motion;
}

}  // namespace pivot
