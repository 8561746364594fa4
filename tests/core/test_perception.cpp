// Tests of perception against clouds sampled here (not by the depth simulator): a shelf of sampled
// planes and a box or cylinder on its floor, seen whole or from three cameras with noise and holes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "pivot/perception.hpp"

namespace pivot {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct SceneSpec {
  double shelf_yaw = 0.1;
  double length = 0.47, depth = 0.19, height = 0.31, wall = 0.015;
  double spacing = 0.005;  // shelf sample spacing
  double object_spacing = 0.003;
  double sigma = 0.0;      // Gaussian noise per coordinate
  bool all_faces = true;   // false: only what the three cameras face
  int holes = 0;           // random spherical holes of 1.5 cm radius
  bool right_wall = true;  // false: a corner shelf (left and back walls only)
  bool divider = false;    // a slab of thickness `wall` at x_S = 0 across the depth, full height
  unsigned seed = 1;
};

Eigen::Isometry3d shelf_pose(const SceneSpec& s) {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.translation() = Eigen::Vector3d(0.0, 0.30, 0.10);
  X_WS.linear() = Eigen::AngleAxisd(s.shelf_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X_WS;
}

// Object truth in the shelf frame: at (x, y) on the floor, rotated by R_SO, resting on it.
ObjectPrimitive make_object(PrimitiveType type, const Eigen::Vector3d& dims, double x, double y,
                            const Eigen::Matrix3d& R_SO, const SceneSpec& s) {
  ObjectPrimitive o;
  o.type = type;
  o.dimensions = dims;
  double rest = 0.5 * R_SO.row(2).cwiseAbs().dot(dims);  // cuboid: half height after rotation
  if (type == PrimitiveType::kCylinder) {
    const double c = std::abs(R_SO(2, 2));
    rest = c > 0.99 ? 0.5 * dims.z() : 0.5 * dims.x();
  }
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.linear() = R_SO;
  X_SO.translation() = Eigen::Vector3d(x, y, rest);
  o.X_WO = shelf_pose(s) * X_SO;
  return o;
}

class CloudBuilder {
 public:
  explicit CloudBuilder(const SceneSpec& s) : s_(s), rng_(s.seed), X_WS_(shelf_pose(s)) {
    cameras_S_ = {{-0.4, -0.5, 0.45}, {0.0, -0.6, 0.5}, {0.4, -0.5, 0.45}};
  }

  // Rectangle origin + u·[0,1] + v·[0,1] in S, outward normal n (for visibility).
  void patch(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
             const Eigen::Vector3d& n, double spacing, const ObjectPrimitive* skip_inside) {
    const int nu = std::max(1, static_cast<int>(u.norm() / spacing));
    const int nv = std::max(1, static_cast<int>(v.norm() / spacing));
    for (int i = 0; i <= nu; ++i)
      for (int j = 0; j <= nv; ++j) {
        const Eigen::Vector3d p = o + u * i / nu + v * j / nv;
        if (skip_inside && inside(*skip_inside, X_WS_ * p)) continue;
        add(p, n);
      }
  }

  void shelf(const ObjectPrimitive* object) {
    const double L = s_.length, D = s_.depth, H = s_.height, t = s_.wall, sp = s_.spacing;
    const Eigen::Vector3d X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    patch({-L / 2, 0, 0}, L * X, D * Y, Z, sp, object);                         // floor top
    patch({-L / 2 - t, 0, -0.02}, (L + 2 * t) * X, 0.02 * Z, -Y, sp, nullptr);  // floor front
    patch({-L / 2, 0, 0}, D * Y, H * Z, X, sp, object);                         // left inner
    if (s_.right_wall) patch({L / 2, 0, 0}, D * Y, H * Z, -X, sp, object);      // right inner
    if (!s_.right_wall) {  // the floor board runs on; the back wall's end shows
      patch({L / 2, 0, 0}, t * X, (D + t) * Y, Z, sp, nullptr);
      patch({L / 2, D, 0}, t * Y, H * Z, X, sp, nullptr);
    }
    patch({-L / 2, D, 0}, L * X, H * Z, -Y, sp, object);            // back inner
    patch({-L / 2 - t, 0, H}, t * X, (D + t) * Y, Z, sp, nullptr);  // wall tops
    if (s_.right_wall) patch({L / 2, 0, H}, t * X, (D + t) * Y, Z, sp, nullptr);
    patch({-L / 2, D, H}, L * X, t * Y, Z, sp, nullptr);
    patch({-L / 2 - t, 0, -0.02}, t * X, (H + 0.02) * Z, -Y, sp, nullptr);  // wall front edges
    if (s_.right_wall) patch({L / 2, 0, -0.02}, t * X, (H + 0.02) * Z, -Y, sp, nullptr);
    if (s_.divider) {
      patch({-t / 2, 0, 0}, D * Y, H * Z, -X, sp, object);  // divider faces
      patch({t / 2, 0, 0}, D * Y, H * Z, X, sp, object);
      patch({-t / 2, 0, 0}, t * X, H * Z, -Y, sp, nullptr);  // its front edge and top
      patch({-t / 2, 0, H}, t * X, D * Y, Z, sp, nullptr);
    }
  }

  void box(const ObjectPrimitive& o) {
    const Eigen::Isometry3d X_SO = X_WS_.inverse() * o.X_WO;
    const Eigen::Vector3d h = 0.5 * o.dimensions;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = -1; side <= 1; side += 2) {
        const int a = (axis + 1) % 3, b = (axis + 2) % 3;
        Eigen::Vector3d corner = -h, u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(),
                        n = Eigen::Vector3d::Zero();
        corner(axis) = side * h(axis);
        u(a) = 2 * h(a);
        v(b) = 2 * h(b);
        n(axis) = side;
        patch(X_SO * corner, X_SO.linear() * u, X_SO.linear() * v, X_SO.linear() * n,
              s_.object_spacing, nullptr);
      }
  }

  void cylinder(const ObjectPrimitive& o) {
    const Eigen::Isometry3d X_SO = X_WS_.inverse() * o.X_WO;
    const double r = 0.5 * o.dimensions.x(), h = 0.5 * o.dimensions.z(), sp = s_.object_spacing;
    const int nt = static_cast<int>(2 * M_PI * r / sp), nz = static_cast<int>(2 * h / sp);
    for (int i = 0; i < nt; ++i) {
      const double a = 2 * M_PI * i / nt;
      const Eigen::Vector3d n(std::cos(a), std::sin(a), 0);
      for (int j = 0; j <= nz; ++j)
        add(X_SO * Eigen::Vector3d(r * n.x(), r * n.y(), -h + 2 * h * j / nz), X_SO.linear() * n);
    }
    for (double x = -r; x <= r; x += sp)
      for (double y = -r; y <= r; y += sp)
        if (x * x + y * y <= r * r)
          for (int side = -1; side <= 1; side += 2)
            add(X_SO * Eigen::Vector3d(x, y, side * h),
                X_SO.linear() * Eigen::Vector3d(0, 0, side));
  }

  std::vector<Eigen::Vector3f> finish() {
    std::uniform_real_distribution<double> ux(-s_.length / 2, s_.length / 2), uy(0, s_.depth),
        uz(0, s_.height);
    std::vector<Eigen::Vector3d> holes;
    for (int k = 0; k < s_.holes; ++k) holes.emplace_back(ux(rng_), uy(rng_), uz(rng_) * 0.5);
    std::vector<Eigen::Vector3f> cloud;
    for (const Eigen::Vector3d& p_S : points_S_) {
      bool in_hole = false;
      for (const Eigen::Vector3d& c : holes) in_hole |= (p_S - c).norm() < 0.015;
      if (!in_hole) cloud.push_back((X_WS_ * p_S).cast<float>());
    }
    return cloud;
  }

 private:
  static bool inside(const ObjectPrimitive& o, const Eigen::Vector3d& p_W) {
    const Eigen::Vector3d p = o.X_WO.inverse() * p_W;
    const Eigen::Vector3d h = 0.5 * o.dimensions + Eigen::Vector3d::Constant(0.001);
    if (o.type == PrimitiveType::kCylinder)
      return p.head<2>().norm() < h.x() && std::abs(p.z()) < h.z();
    return (p.cwiseAbs() - h).maxCoeff() < 0;
  }

  void add(const Eigen::Vector3d& p_S, const Eigen::Vector3d& n_S) {
    if (!s_.all_faces) {
      bool seen = false;
      for (const Eigen::Vector3d& c : cameras_S_) seen |= (c - p_S).dot(n_S) > 1e-9;
      if (!seen) return;
    }
    Eigen::Vector3d p = p_S;
    if (s_.sigma > 0)
      for (int k = 0; k < 3; ++k) p(k) += noise_(rng_) * s_.sigma;
    points_S_.push_back(p);
  }

  SceneSpec s_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  Eigen::Isometry3d X_WS_;
  std::vector<Eigen::Vector3d> cameras_S_;
  std::vector<Eigen::Vector3d> points_S_;
};

std::vector<Eigen::Vector3f> scene_cloud(const SceneSpec& s, const ObjectPrimitive& object) {
  CloudBuilder b(s);
  b.shelf(&object);
  if (object.type == PrimitiveType::kCuboid)
    b.box(object);
  else
    b.cylinder(object);
  return b.finish();
}

PerceptionResult perceive_ok(const std::vector<Eigen::Vector3f>& cloud) {
  PerceptionResult result;
  const logs::Status status = perceive(cloud, PerceptionOptions{}, result);
  EXPECT_TRUE(status.is_ok()) << status.message();
  return result;
}

Eigen::Matrix3d rot(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(Perception, ExactCuboidRecoversPoseAndSize) {
  SceneSpec s;
  const ObjectPrimitive truth = make_object(PrimitiveType::kCuboid, {0.10, 0.06, 0.15}, 0.02, 0.09,
                                            rot(0.3, Eigen::Vector3d::UnitZ()), s);
  const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
  const PrimitiveError e = compare_primitives(r.object, truth);
  EXPECT_TRUE(e.type_matches);
  EXPECT_LT(e.max_dimension_error, 0.001) << e.dimension_error.transpose();
  EXPECT_LT(e.rotation_error, 0.5 * kDeg);
  EXPECT_LT(e.position_error, 0.001);
  EXPECT_GE(r.planes.size(), 4u);
  EXPECT_GT(r.object.confidence, 0.3);
}

TEST(Perception, NoisyPartialCuboidInYawsAndStablePoses) {
  const std::vector<Eigen::Matrix3d> poses = {Eigen::Matrix3d::Identity(),
                                              rot(M_PI / 2, Eigen::Vector3d::UnitX()),
                                              rot(M_PI / 2, Eigen::Vector3d::UnitY())};
  int k = 0;
  for (double yaw : {0.0, 0.5, 1.0, 1.4})
    for (const Eigen::Matrix3d& pose : poses) {
      SceneSpec s;
      s.sigma = 0.0015;
      s.all_faces = false;
      s.holes = 4;
      s.seed = 10 + k++;
      s.shelf_yaw = -0.15 + 0.1 * k / 4;
      const ObjectPrimitive truth =
          make_object(PrimitiveType::kCuboid, {0.09, 0.05, 0.14}, 0.0, 0.095,
                      rot(yaw, Eigen::Vector3d::UnitZ()) * pose, s);
      const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
      const PrimitiveError e = compare_primitives(r.object, truth);
      EXPECT_TRUE(e.type_matches) << "yaw " << yaw << " pose " << k;
      EXPECT_LT(e.max_dimension_error, 0.005)
          << "yaw " << yaw << " pose " << k << ": " << e.dimension_error.transpose();
      EXPECT_LT(e.rotation_error, 3 * kDeg) << "yaw " << yaw << " pose " << k;
      EXPECT_LT(e.position_error, 0.006) << "yaw " << yaw << " pose " << k;
    }
}

TEST(Perception, ExactStandingCylinder) {
  SceneSpec s;
  const ObjectPrimitive truth = make_object(PrimitiveType::kCylinder, {0.07, 0.07, 0.12}, -0.05,
                                            0.1, Eigen::Matrix3d::Identity(), s);
  const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
  const PrimitiveError e = compare_primitives(r.object, truth);
  EXPECT_TRUE(e.type_matches);
  EXPECT_LT(e.max_dimension_error, 0.001) << e.dimension_error.transpose();
  EXPECT_LT(e.rotation_error, 0.5 * kDeg);
  EXPECT_LT(e.position_error, 0.001);
}

TEST(Perception, NoisyCylinderStandingAndLying) {
  const std::vector<Eigen::Matrix3d> poses = {
      Eigen::Matrix3d::Identity(), rot(M_PI / 2, Eigen::Vector3d::UnitX()),
      rot(0.6, Eigen::Vector3d::UnitZ()) * rot(M_PI / 2, Eigen::Vector3d::UnitY())};
  unsigned seed = 40;
  for (const Eigen::Matrix3d& pose : poses) {
    SceneSpec s;
    s.sigma = 0.0015;
    s.all_faces = false;
    s.holes = 3;
    s.seed = seed++;
    const ObjectPrimitive truth =
        make_object(PrimitiveType::kCylinder, {0.066, 0.066, 0.12}, 0.03, 0.095, pose, s);
    const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
    const PrimitiveError e = compare_primitives(r.object, truth);
    EXPECT_TRUE(e.type_matches) << "seed " << s.seed;
    EXPECT_LT(e.max_dimension_error, 0.005)
        << "seed " << s.seed << ": " << e.dimension_error.transpose();
    EXPECT_LT(e.rotation_error, 3 * kDeg) << "seed " << s.seed;
  }
}

TEST(Perception, ObjectAgainstWallGivesContactsOnWallAndFloor) {
  SceneSpec s;
  const Eigen::Vector3d dims(0.08, 0.06, 0.12);
  const ObjectPrimitive truth =
      make_object(PrimitiveType::kCuboid, dims, -s.length / 2 + 0.5 * dims.x() + 0.001, 0.09,
                  Eigen::Matrix3d::Identity(), s);
  const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
  int floor_contacts = 0, wall_candidates = 0;
  for (const ContactCandidate& c : r.contacts) {
    const PlaneRole role = r.planes[c.plane_index].role;
    floor_contacts += role == PlaneRole::kFloor && c.in_contact;
    wall_candidates += role == PlaneRole::kLeftWall;
  }
  EXPECT_GT(floor_contacts, 20);
  EXPECT_GT(wall_candidates, 20);
}

int count_role(const PerceptionResult& r, PlaneRole role) {
  return static_cast<int>(std::count_if(r.planes.begin(), r.planes.end(),
                                        [&](const EnvironmentPlane& p) { return p.role == role; }));
}

// A divider wall is environment (two kMiddleWall planes, one per face), not a second object, for
// an object beside it and for one in the middle of its compartment.
TEST(Perception, MiddleDividerIsEnvironment) {
  for (const double gap : {0.003, 0.06}) {
    SceneSpec s;
    s.divider = true;
    s.all_faces = false;
    s.sigma = 0.0012;
    s.spacing = 0.003;
    const Eigen::Vector3d dims(0.06, 0.08, 0.10);
    const ObjectPrimitive truth =
        make_object(PrimitiveType::kCuboid, dims, s.wall / 2 + gap + 0.5 * dims.x(), 0.10,
                    Eigen::Matrix3d::Identity(), s);
    const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
    EXPECT_EQ(count_role(r, PlaneRole::kMiddleWall), 2) << "gap " << gap;
    for (const EnvironmentPlane& p : r.planes) {
      if (p.role != PlaneRole::kMiddleWall) continue;
      // Faces at x_S = ±wall/2, normals along ±x_S.
      const Eigen::Vector3d x_W = shelf_pose(s).linear().col(0);
      EXPECT_GT(std::abs(p.normal_W.dot(x_W)), std::cos(2 * kDeg));
      EXPECT_NEAR(std::abs(p.offset - p.normal_W.dot(shelf_pose(s).translation())), s.wall / 2,
                  0.002);
    }
    const PrimitiveError e = compare_primitives(r.object, truth);
    EXPECT_TRUE(e.type_matches) << "gap " << gap;
    EXPECT_LT(e.max_dimension_error, 0.004)
        << "gap " << gap << ": " << e.dimension_error.transpose();
    EXPECT_LT(e.position_error, 0.004) << "gap " << gap;
  }
}

// Without a divider nothing is reported as one, even with a tall thin object near the front.
TEST(Perception, TallThinObjectIsNotADivider) {
  SceneSpec s;
  s.all_faces = false;
  s.sigma = 0.0012;
  const ObjectPrimitive truth = make_object(PrimitiveType::kCuboid, {0.03, 0.14, 0.25}, 0.05, 0.09,
                                            Eigen::Matrix3d::Identity(), s);
  const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
  EXPECT_EQ(count_role(r, PlaneRole::kMiddleWall), 0);
  const PrimitiveError e = compare_primitives(r.object, truth);
  EXPECT_LT(e.max_dimension_error, 0.004) << e.dimension_error.transpose();
}

// A corner shelf (no right wall): the right side is open, not a copy of the back wall that would
// swallow the object; the object sits in the left-back corner.
TEST(Perception, CornerShelfWithoutRightWall) {
  SceneSpec s;
  s.right_wall = false;
  s.all_faces = false;
  s.sigma = 0.0012;
  const Eigen::Vector3d dims(0.07, 0.05, 0.09);
  const ObjectPrimitive truth =
      make_object(PrimitiveType::kCuboid, dims, -s.length / 2 + 0.5 * dims.x() + 0.004,
                  s.depth - 0.5 * dims.y() - 0.004, Eigen::Matrix3d::Identity(), s);
  const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
  EXPECT_EQ(count_role(r, PlaneRole::kRightWall), 0);
  EXPECT_EQ(count_role(r, PlaneRole::kLeftWall), 1);
  EXPECT_EQ(count_role(r, PlaneRole::kBackWall), 1);
  const PrimitiveError e = compare_primitives(r.object, truth);
  EXPECT_TRUE(e.type_matches);
  EXPECT_LT(e.max_dimension_error, 0.004) << e.dimension_error.transpose();
  EXPECT_LT(e.position_error, 0.004);
}

// A low flat object (2 cm: the old fixed 1 cm floor band took half of it) is kept apart from the
// floor: the band shrinks to 3 × the floor fit's rms.
TEST(Perception, LowFlatObjectIsNotFloor) {
  for (const double sigma : {0.0, 0.0012}) {
    SceneSpec s;
    s.all_faces = false;
    s.sigma = sigma;
    const Eigen::Vector3d dims(0.09, 0.07, 0.02);
    const ObjectPrimitive truth = make_object(PrimitiveType::kCuboid, dims, 0.03, 0.09,
                                              rot(0.4, Eigen::Vector3d::UnitZ()), s);
    const PerceptionResult r = perceive_ok(scene_cloud(s, truth));
    const PrimitiveError e = compare_primitives(r.object, truth);
    EXPECT_TRUE(e.type_matches) << "sigma " << sigma;
    EXPECT_LT(e.max_dimension_error, 0.004)
        << "sigma " << sigma << ": " << e.dimension_error.transpose();
    EXPECT_LT(e.position_error, 0.004) << "sigma " << sigma;
  }
}

std::string perceive_error(const std::vector<Eigen::Vector3f>& cloud) {
  PerceptionResult result;
  const logs::Status status = perceive(cloud, PerceptionOptions{}, result);
  EXPECT_FALSE(status.is_ok());
  return status.message();
}

TEST(Perception, BadInputGivesClearErrors) {
  EXPECT_EQ(perceive_error({}), "empty cloud: no points to perceive");
  std::vector<Eigen::Vector3f> nans(500, Eigen::Vector3f::Constant(NAN));
  EXPECT_EQ(perceive_error(nans),
            "cloud has 0 finite points (500 non-finite dropped): need at least 200");

  SceneSpec s;
  CloudBuilder shelf_only(s);
  shelf_only.shelf(nullptr);
  EXPECT_EQ(perceive_error(shelf_only.finish()), "no object found: all points are on the shelf");

  const ObjectPrimitive a = make_object(PrimitiveType::kCuboid, {0.05, 0.05, 0.10}, -0.12, 0.09,
                                        Eigen::Matrix3d::Identity(), s);
  const ObjectPrimitive b = make_object(PrimitiveType::kCuboid, {0.06, 0.05, 0.08}, 0.12, 0.09,
                                        Eigen::Matrix3d::Identity(), s);
  CloudBuilder two(s);
  two.shelf(&a);
  two.box(a);
  two.box(b);
  const std::string two_error = perceive_error(two.finish());
  EXPECT_EQ(two_error.rfind("2 objects found", 0), 0u) << two_error;

  std::vector<Eigen::Vector3f> cloud = scene_cloud(s, a);
  std::vector<Eigen::Vector3f> mm = cloud;
  for (Eigen::Vector3f& p : mm) p *= 1000.0f;
  const std::string mm_error = perceive_error(mm);
  EXPECT_NE(mm_error.find("is it in millimetres?"), std::string::npos) << mm_error;
  EXPECT_EQ(mm_error.rfind("cloud spans ", 0), 0u) << mm_error;

  // NaN points among a good cloud are dropped and counted.
  for (int k = 0; k < 37; ++k) cloud.push_back(Eigen::Vector3f(NAN, 0, INFINITY));
  PerceptionResult r;
  ASSERT_TRUE(perceive(cloud, PerceptionOptions{}, r).is_ok());
  EXPECT_EQ(r.diagnostics.dropped_non_finite, 37);
  EXPECT_LT(compare_primitives(r.object, a).max_dimension_error, 0.001);
}

// One box whose cloud a shadow cuts in two (a 3 cm band across its length removed): by default
// two objects, an error; kept largest, a box of about half the length; merged (a task's one
// object), the whole box.
TEST(Perception, AnObjectSplitInTwoIsMergedWhenTheSceneHoldsOne) {
  SceneSpec s;
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.14, 0.05, 0.06}, 0.0, 0.09,
                                          Eigen::Matrix3d::Identity(), s);
  std::vector<Eigen::Vector3f> cloud = scene_cloud(s, box);
  const Eigen::Isometry3d X_OW = box.X_WO.inverse();
  std::erase_if(cloud, [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3d q = X_OW * p.cast<double>();
    return std::abs(q.x()) < 0.015 && (q.cwiseAbs() - 0.5 * box.dimensions).maxCoeff() < 0.004;
  });
  EXPECT_EQ(perceive_error(cloud).rfind("2 objects found", 0), 0u);
  PerceptionOptions largest;
  largest.allow_multiple_objects = true;
  PerceptionResult r;
  ASSERT_TRUE(perceive(cloud, largest, r).is_ok());
  EXPECT_LT(r.object.dimensions.maxCoeff(), 0.08);  // one piece: 5.5 cm long
  PerceptionOptions merged;
  merged.merge_object_clusters = true;
  ASSERT_TRUE(perceive(cloud, merged, r).is_ok());
  const PrimitiveError e = compare_primitives(r.object, box);
  EXPECT_TRUE(e.type_matches);
  EXPECT_LT(e.max_dimension_error, 0.006) << e.dimension_error.transpose();
  EXPECT_LT(e.position_error, 0.004);
  ASSERT_FALSE(r.diagnostics.warnings.empty());
  EXPECT_NE(r.diagnostics.warnings.back().find("merged into the one object"), std::string::npos);
}

TEST(Perception, SymmetryAwareErrors) {
  const Eigen::Matrix3d R = rot(0.7, Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(cuboid_rotation_error(R, R * rot(M_PI / 2, Eigen::Vector3d::UnitZ())), 0.0, 1e-7);
  EXPECT_NEAR(cuboid_rotation_error(R, R * rot(M_PI, Eigen::Vector3d::UnitX())), 0.0, 1e-7);
  EXPECT_NEAR(cuboid_rotation_error(R, R * rot(0.1, Eigen::Vector3d::UnitY())), 0.1, 1e-7);
  EXPECT_NEAR(cuboid_rotation_error(R, R * rot(M_PI / 4, Eigen::Vector3d::UnitZ())), M_PI / 4,
              1e-7);
  EXPECT_NEAR(cylinder_axis_error(R, R * rot(1.0, Eigen::Vector3d::UnitZ())), 0.0, 1e-7);
  EXPECT_NEAR(cylinder_axis_error(R, R * rot(M_PI, Eigen::Vector3d::UnitX())), 0.0, 1e-7);
  EXPECT_NEAR(cylinder_axis_error(R, R * rot(0.2, Eigen::Vector3d::UnitX())), 0.2, 1e-7);

  ObjectPrimitive truth, estimate;
  truth.dimensions = {0.1, 0.2, 0.3};
  truth.X_WO.linear() = R;
  estimate.dimensions = {0.201, 0.1, 0.3};  // axes relabelled: x ↔ y
  estimate.X_WO.linear() = R * rot(M_PI / 2, Eigen::Vector3d::UnitZ());
  const PrimitiveError e = compare_primitives(estimate, truth);
  EXPECT_NEAR(e.rotation_error, 0.0, 1e-7);
  EXPECT_NEAR(e.max_dimension_error, 0.001, 1e-9);
}

}  // namespace
}  // namespace pivot
