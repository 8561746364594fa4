// The object's contacts with the environment and their modes (hfvc_shelf.hpp).
#include <Eigen/Dense>
#include <cmath>

#include "pivot/hfvc_shelf.hpp"

namespace pivot {
namespace {

using Eigen::Vector3d;
using logs::Status;

bool finite_pose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

bool inside_patch(const EnvironmentPlane& plane, const Vector3d& p_W, double margin) {
  const Vector3d d = p_W - plane.centre_W;
  return std::abs(d.dot(plane.axis_u_W)) <= plane.half_size.x() + margin &&
         std::abs(d.dot(plane.axis_v_W)) <= plane.half_size.y() + margin;
}

// Eight points on each rim of a cylinder (radius r, half height hz, axis O z), the first of each
// at angle a0 about the axis from O x.
void rim_points(double r, double hz, double a0, std::vector<Vector3d>& out) {
  for (double z : {-hz, hz})
    for (int k = 0; k < 8; ++k) {
      const double a = a0 + k * M_PI / 4.0;
      out.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
}

}  // namespace

std::vector<Vector3d> primitive_support_points(const ObjectPrimitive& object) {
  std::vector<Vector3d> points;
  const Vector3d h = 0.5 * object.dimensions;
  if (object.type == PrimitiveType::kCuboid) {
    for (int i = 0; i < 8; ++i)
      points.emplace_back((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(),
                          (i & 4 ? 1 : -1) * h.z());
  } else {
    rim_points(h.x(), h.z(), 0.0, points);
  }
  return points;
}

std::vector<Vector3d> plane_support_points(const ObjectPrimitive& object,
                                           const Eigen::Isometry3d& X_WO,
                                           const Eigen::Isometry3d& X_WG, const Vector3d& n_W,
                                           double flat_tolerance) {
  if (object.type == PrimitiveType::kCuboid) return primitive_support_points(object);
  // A rim's point nearest the plane lies along −(n's part across the axis), in O: at X_WO when the
  // rim is tilted to the plane, else at the subgoal (where a topple's pivot point is lowest).
  const double r = 0.5 * object.dimensions.x();
  Vector3d n_O = X_WO.linear().transpose() * n_W;
  if (2 * r * n_O.head<2>().norm() <= flat_tolerance) n_O = X_WG.linear().transpose() * n_W;
  const double a0 = n_O.head<2>().norm() > 1e-9 ? std::atan2(-n_O.y(), -n_O.x()) : 0.0;
  std::vector<Vector3d> points;
  rim_points(r, 0.5 * object.dimensions.z(), a0, points);
  return points;
}

Vector3d contact_position(const EnvironmentContact& c, const Eigen::Isometry3d& X_WO) {
  if (c.mode != ContactMode::kSliding) return c.p_W;
  const Vector3d p = X_WO * c.p_O;
  return p - c.n_W * c.n_W.dot(p - c.p_W);
}

const char* contact_mode_name(ContactMode mode) {
  switch (mode) {
    case ContactMode::kSticking:
      return "sticking";
    case ContactMode::kSliding:
      return "sliding";
    case ContactMode::kSeparating:
      return "separating";
  }
  return "?";
}

Status find_environment_contacts(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WO,
                                 const Eigen::Isometry3d& X_WG,
                                 std::span<const EnvironmentPlane> planes,
                                 const ContactModeOptions& options,
                                 std::vector<EnvironmentContact>& out) {
  out.clear();
  if (!finite_pose(X_WO) || !finite_pose(X_WG))
    return Status::error("environment contacts: non-finite object or subgoal pose");
  if (planes.empty()) return Status::error("environment contacts: no environment planes");
  const double margin = object.dimensions.maxCoeff();
  std::vector<Vector3d> points = primitive_support_points(object);
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const EnvironmentPlane& plane = planes[i];
    if (options.exact_cylinder_support)
      points = plane_support_points(object, X_WO, X_WG, plane.normal_W, options.contact_distance);
    for (const Vector3d& p_O : points) {
      const Vector3d p_W = X_WO * p_O, p_WG = X_WG * p_O;
      const double d = plane.normal_W.dot(p_W) - plane.offset;
      if (std::abs(d) > options.contact_distance || !inside_patch(plane, p_W, margin)) continue;
      EnvironmentContact c;
      c.p_W = p_W - d * plane.normal_W;
      c.p_O = p_O;
      c.n_W = plane.normal_W;
      c.mu = plane.role == PlaneRole::kFloor ? options.floor_friction : options.wall_friction;
      c.plane = static_cast<int>(i);
      // The mode: where the same material point is at the subgoal.
      const double d_goal = plane.normal_W.dot(p_WG) - plane.offset;
      Vector3d t = p_WG - p_W;
      t -= plane.normal_W * plane.normal_W.dot(t);
      if (d_goal > options.separation_distance) {
        c.mode = ContactMode::kSeparating;
      } else if (t.norm() > options.sliding_distance) {
        c.mode = ContactMode::kSliding;
        c.slide_W = t.normalized();
      } else {
        c.mode = ContactMode::kSticking;
      }
      out.push_back(c);
    }
  }
  return Status::ok();
}

}  // namespace pivot
