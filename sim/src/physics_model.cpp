// Building the contact engine's world: shapes, masses and inertias, friction, and the fingertip.
#include <cmath>

#include "pivot/sim/data_dir.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim {

namespace {

bool finite_pose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

// A rigid pose: finite, with a proper rotation (no scale, shear or reflection).
bool rigid_pose(const Eigen::Isometry3d& X) {
  if (!finite_pose(X)) return false;
  const Eigen::Matrix3d R = X.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6 &&
         R.determinant() > 0;
}

Status check_positive(const std::string& what, double value) {
  if (!std::isfinite(value) || value <= 0)
    return Status::error(what + " must be positive and finite (got " + std::to_string(value) + ")");
  return Status::ok();
}

Status check_size(const std::string& name, const Eigen::Vector3d& size) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(size[i]) || size[i] <= 0)
      return Status::error(name + ": size[" + std::to_string(i) +
                           "] must be positive and finite (got " + std::to_string(size[i]) + ")");
  }
  return Status::ok();
}

// Volume, centroid and inertia about the centroid of a convex hull at unit density, by
// tetrahedra from the hull's centre to each fanned face triangle.
void hull_mass_properties(const ConvexHull& h, double& volume, Eigen::Vector3d& com,
                          Eigen::Matrix3d& inertia_unit_density) {
  volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ x xᵀ dV about h.centre
  for (const auto& f : h.faces) {
    for (std::size_t k = 1; k + 1 < f.loop.size(); ++k) {
      const Eigen::Vector3d a = h.vertices[f.loop[0]] - h.centre,
                            b = h.vertices[f.loop[k]] - h.centre,
                            c = h.vertices[f.loop[k + 1]] - h.centre;
      const double det = a.dot(b.cross(c));
      volume += det / 6.0;
      first += det / 24.0 * (a + b + c);
      const Eigen::Vector3d s = a + b + c;
      second += det / 120.0 *
                (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  }
  const Eigen::Vector3d offset = first / volume;  // centroid relative to h.centre
  com = h.centre + offset;
  const Eigen::Matrix3d C = second - volume * offset * offset.transpose();
  inertia_unit_density = C.trace() * Eigen::Matrix3d::Identity() - C;
}

}  // namespace

PhysicsModel::PhysicsModel(PhysicsOptions options) : options_(std::move(options)) {}

Status check_physics_options(const PhysicsOptions& o) {
  const auto bad = [](const std::string& what) {
    return Status::error("physics options: " + what);
  };
  if (!(o.control_dt > 0) || !std::isfinite(o.control_dt))
    return bad("control_dt must be positive and finite");
  if (o.substeps < 1 || o.substeps > 1000) return bad("substeps must be in 1..1000");
  if (!o.gravity.allFinite()) return bad("gravity must be finite");
  if (!(o.contact_margin >= 0) || !std::isfinite(o.contact_margin))
    return bad("contact_margin must be finite and non-negative");
  if (!(o.stabilisation >= 0 && o.stabilisation <= 1))
    return bad("stabilisation must be in [0, 1]");
  if (!(o.normal_compliance >= 0) || !std::isfinite(o.normal_compliance))
    return bad("normal_compliance must be finite and non-negative");
  if (o.max_iterations < 1) return bad("max_iterations must be at least 1");
  if (!(o.tolerance > 0) || !std::isfinite(o.tolerance))
    return bad("tolerance must be positive and finite");
  const FrictionDefaults& f = o.friction;
  for (double mu : {f.shelf_wall, f.shelf_bottom, f.object, f.finger})
    if (!(mu >= 0) || !std::isfinite(mu))
      return bad("friction coefficients must be finite and non-negative");
  if (o.cylinder_segments < 3) return bad("cylinder_segments must be at least 3");
  return Status::ok();
}

Status PhysicsModel::add_static_box(const std::string& name, const Eigen::Isometry3d& X_WG,
                                    const Eigen::Vector3d& size, Material material, int* index) {
  PIVOT_RETURN_IF_ERROR(check_size(name, size));
  if (!rigid_pose(X_WG))
    return Status::error(name + ": pose is not finite or its rotation is not proper");
  Geometry g;
  g.name = name;
  g.shape.type = ShapeType::kHull;
  g.shape.hull = make_box_hull(size);
  g.body = -1;
  g.X_BG = X_WG;
  g.material = material;
  g.label = material == Material::kShelfBottom ? Label::kShelfBottom : Label::kShelfWall;
  g.size = size;
  if (index) *index = static_cast<int>(geometries_.size());
  geometries_.push_back(std::move(g));
  return Status::ok();
}

Status PhysicsModel::add_body(const std::string& name, Shape shape, const Eigen::Vector3d& size,
                              double mass, const Eigen::Matrix3d& inertia_B,
                              const Eigen::Vector3d& com_O, const Eigen::Isometry3d& X_WO,
                              int* body) {
  PIVOT_RETURN_IF_ERROR(check_positive(name + ": mass", mass));
  if (mass < kMinBodyMass || mass > kMaxBodyMass)
    return Status::error(name + ": mass must be within 1e-6 to 1e4 kg (got " +
                         std::to_string(mass) + ")");
  if (!rigid_pose(X_WO))
    return Status::error(name + ": pose is not finite or its rotation is not proper");
  Geometry g;
  g.name = name;
  g.shape = std::move(shape);
  g.body = static_cast<int>(bodies_.size());
  g.X_BG = Eigen::Translation3d(-com_O) * Eigen::Isometry3d::Identity();
  g.material = Material::kObject;
  g.label = Label::kObject;
  g.size = size;
  RigidBody b;
  b.name = name;
  b.mass = mass;
  b.inertia_B = inertia_B;
  b.geometry = static_cast<int>(geometries_.size());
  b.X_WB_initial = X_WO * Eigen::Translation3d(com_O);
  if (body) *body = g.body;
  geometries_.push_back(std::move(g));
  bodies_.push_back(std::move(b));
  return Status::ok();
}

Status PhysicsModel::add_box(const std::string& name, const Eigen::Vector3d& size, double mass,
                             const Eigen::Isometry3d& X_WO, int* body) {
  PIVOT_RETURN_IF_ERROR(check_size(name, size));
  Shape s;
  s.type = ShapeType::kHull;
  s.hull = make_box_hull(size);
  const Eigen::Vector3d q = size.cwiseProduct(size);
  const Eigen::Matrix3d I =
      Eigen::Vector3d(q.y() + q.z(), q.x() + q.z(), q.x() + q.y()).asDiagonal() * (mass / 12.0);
  return add_body(name, std::move(s), size, mass, I, Eigen::Vector3d::Zero(), X_WO, body);
}

Status PhysicsModel::add_cylinder(const std::string& name, double radius, double height,
                                  double mass, const Eigen::Isometry3d& X_WO, int* body) {
  PIVOT_RETURN_IF_ERROR(check_positive(name + ": radius", radius));
  PIVOT_RETURN_IF_ERROR(check_positive(name + ": height", height));
  if (options_.cylinder_segments < 3) return Status::error("cylinder_segments must be at least 3");
  Shape s;
  s.type = ShapeType::kHull;
  s.hull = make_cylinder_hull(radius, height, options_.cylinder_segments);
  const double side = mass * (3 * radius * radius + height * height) / 12.0;
  const Eigen::Matrix3d I = Eigen::Vector3d(side, side, mass * radius * radius / 2).asDiagonal();
  return add_body(name, std::move(s), Eigen::Vector3d(2 * radius, 2 * radius, height), mass, I,
                  Eigen::Vector3d::Zero(), X_WO, body);
}

Status PhysicsModel::add_mesh(const std::string& name, const TriangleMesh& mesh, double mass,
                              const Eigen::Isometry3d& X_WO, int* body) {
  Shape s;
  s.type = ShapeType::kHull;
  PIVOT_RETURN_IF_ERROR(make_hull_from_mesh(mesh, s.hull).with_context(name));
  double volume;
  Eigen::Vector3d com;
  Eigen::Matrix3d I;
  hull_mass_properties(s.hull, volume, com, I);
  if (!(volume > 1e-12)) return Status::error(name + ": mesh encloses no volume");
  return add_body(name, std::move(s), Eigen::Vector3d::Zero(), mass, I * (mass / volume), com, X_WO,
                  body);
}

Status PhysicsModel::add_fingertip(const FingertipSpec& spec, const Eigen::Isometry3d& X_WF) {
  if (fingertip_ >= 0) return Status::error("the world already has a fingertip");
  PIVOT_RETURN_IF_ERROR(check_positive("fingertip mass", spec.mass));
  PIVOT_RETURN_IF_ERROR(check_positive("fingertip rotational_inertia", spec.rotational_inertia));
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(spec.gains.Sv[i]) || spec.gains.Sv[i] < 0 ||
        !std::isfinite(spec.gains.D[i]) || spec.gains.D[i] < 0 || !std::isfinite(spec.gains.Sf[i]))
      return Status::error("fingertip gains must be finite, Sv and D non-negative");
  }
  Shape s;
  Eigen::Vector3d size;
  if (spec.shape == ShapeType::kSphere) {
    PIVOT_RETURN_IF_ERROR(check_positive("fingertip radius", spec.radius));
    s.type = ShapeType::kSphere;
    s.radius = spec.radius;
    size = Eigen::Vector3d::Constant(2 * spec.radius);
  } else {
    PIVOT_RETURN_IF_ERROR(check_size("fingertip box_size", spec.box_size));
    s.type = ShapeType::kHull;
    s.hull = make_box_hull(spec.box_size);
    size = spec.box_size;
  }
  int body;
  PIVOT_RETURN_IF_ERROR(add_body("fingertip", std::move(s), size, spec.mass,
                                 Eigen::Matrix3d::Identity() * spec.rotational_inertia,
                                 Eigen::Vector3d::Zero(), X_WF, &body));
  bodies_[body].driven = true;
  geometries_[bodies_[body].geometry].material = Material::kFinger;
  geometries_[bodies_[body].geometry].label = Label::kRobot;
  fingertip_ = body;
  fingertip_spec_ = spec;
  return Status::ok();
}

Status PhysicsModel::add_pad(const std::string& name, const PadSpec& spec,
                             const Eigen::Isometry3d& X_WP, int* body) {
  PIVOT_RETURN_IF_ERROR(check_size(name + " box_size", spec.box_size));
  PIVOT_RETURN_IF_ERROR(check_positive(name + " rotational_inertia", spec.rotational_inertia));
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(spec.stiffness[i]) || spec.stiffness[i] < 0 ||
        !std::isfinite(spec.damping[i]) || spec.damping[i] < 0)
      return Status::error(name + ": pad stiffness and damping must be finite and non-negative");
  }
  Shape s;
  s.type = ShapeType::kHull;
  s.hull = make_box_hull(spec.box_size);
  int b;
  PIVOT_RETURN_IF_ERROR(add_body(name, std::move(s), spec.box_size, spec.mass,
                                 Eigen::Matrix3d::Identity() * spec.rotational_inertia,
                                 Eigen::Vector3d::Zero(), X_WP, &b));
  bodies_[b].driven = true;
  bodies_[b].pad = static_cast<int>(pads_.size());
  geometries_[bodies_[b].geometry].material = Material::kFinger;
  geometries_[bodies_[b].geometry].label = Label::kRobot;
  pads_.push_back(b);
  pad_specs_.push_back(spec);
  if (body) *body = b;
  return Status::ok();
}

void PhysicsModel::set_arm(std::shared_ptr<const RobotModel> arm, const Eigen::Isometry3d& X_WBase,
                           const Eigen::VectorXd& q_seed) {
  arm_ = std::move(arm);
  X_WBase_ = X_WBase;
  q_seed_ = q_seed;
}

Status PhysicsModel::set_pair_friction(int a, int b, double mu) {
  const int n = static_cast<int>(geometries_.size());
  if (a < 0 || b < 0 || a >= n || b >= n || a == b)
    return Status::error("set_pair_friction: geometries " + std::to_string(a) + " and " +
                         std::to_string(b) + " are not a pair of the " + std::to_string(n));
  if (!std::isfinite(mu) || mu < 0)
    return Status::error("friction coefficient must be finite and non-negative (got " +
                         std::to_string(mu) + ")");
  for (auto& p : pair_friction_) {
    if ((p.a == a && p.b == b) || (p.a == b && p.b == a)) {
      p.mu = mu;
      return Status::ok();
    }
  }
  pair_friction_.push_back({a, b, mu});
  return Status::ok();
}

double PhysicsModel::friction(int a, int b) const {
  for (const auto& p : pair_friction_)
    if ((p.a == a && p.b == b) || (p.a == b && p.b == a)) return p.mu;
  const auto& f = options_.friction;
  const Material ma = geometries_[a].material, mb = geometries_[b].material;
  if (ma == Material::kFinger || mb == Material::kFinger) return f.finger;
  if (ma == Material::kShelfBottom || mb == Material::kShelfBottom) return f.shelf_bottom;
  if (ma == Material::kShelfWall || mb == Material::kShelfWall) return f.shelf_wall;
  return f.object;
}

Status build_physics_model(const Scene& scene, const PhysicsOptions& options,
                           const FingertipSpec* fingertip, const Eigen::Isometry3d& X_WF,
                           PhysicsModel& out) {
  out = PhysicsModel(options);
  for (const Body& b : shelf_bodies(scene.shelf)) {
    Eigen::Vector3d lo, hi;
    mesh_bounds(b.mesh, lo, hi);
    const Eigen::Isometry3d X = b.X_WB * Eigen::Translation3d((lo + hi) / 2);
    PIVOT_RETURN_IF_ERROR(out.add_static_box(
        b.name, X, hi - lo,
        b.label == Label::kShelfBottom ? Material::kShelfBottom : Material::kShelfWall));
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const std::string ctx = "objects[" + std::to_string(i) + "]";
    switch (o.shape) {
      case ObjectShape::kCuboid:
        PIVOT_RETURN_IF_ERROR(out.add_box(o.name, o.dimensions, o.mass, o.X_WO).with_context(ctx));
        break;
      case ObjectShape::kCylinder:
        PIVOT_RETURN_IF_ERROR(
            out.add_cylinder(o.name, o.dimensions.x() / 2, o.dimensions.z(), o.mass, o.X_WO)
                .with_context(ctx));
        break;
      case ObjectShape::kMesh: {
        Body body;
        PIVOT_RETURN_IF_ERROR(object_body(o, body).with_context(ctx));
        PIVOT_RETURN_IF_ERROR(out.add_mesh(o.name, body.mesh, o.mass, o.X_WO).with_context(ctx));
        break;
      }
    }
  }
  if (fingertip) PIVOT_RETURN_IF_ERROR(out.add_fingertip(*fingertip, X_WF));
  if (fingertip && !scene.robot.urdf.empty()) {
    const std::string path = robot_urdf_path(scene.robot.urdf);
    auto arm = std::make_shared<RobotModel>();
    PIVOT_RETURN_IF_ERROR(
        load_robot_model(path, "panda_link0", "panda_fingertip", *arm).with_context("robot.urdf"));
    Eigen::VectorXd q = Eigen::VectorXd::Zero(arm->nq);
    for (int k = 0; k < arm->nq && k < static_cast<int>(scene.robot.q.size()); ++k)
      q[k] = scene.robot.q[k];
    out.set_arm(std::move(arm), scene.robot.X_WBase, q);
  }
  return Status::ok();
}

}  // namespace pivot::sim
