// The shelf front end of HFVC synthesis: contact modes from the two poses, the velocity step
// against a second solver, the force step's answer checked through balance and friction, and the
// choice between force and pure velocity control.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "pivot/hfvc_shelf.hpp"

namespace pivot {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

EnvironmentPlane floor_plane() {
  EnvironmentPlane p;
  p.role = PlaneRole::kFloor;
  p.normal_W = Vector3d::UnitZ();
  p.offset = 0;
  p.centre_W = Vector3d(0, 0.1, 0);
  p.axis_u_W = Vector3d::UnitX();
  p.axis_v_W = Vector3d::UnitY();
  p.half_size = Eigen::Vector2d(0.24, 0.1);
  return p;
}

EnvironmentPlane left_wall() {
  EnvironmentPlane p;
  p.role = PlaneRole::kLeftWall;
  p.normal_W = Vector3d::UnitX();
  p.offset = -0.2;
  p.centre_W = Vector3d(-0.2, 0.1, 0.15);
  p.axis_u_W = Vector3d::UnitY();
  p.axis_v_W = Vector3d::UnitZ();
  p.half_size = Eigen::Vector2d(0.1, 0.15);
  return p;
}

const std::vector<EnvironmentPlane> kPlanes{floor_plane(), left_wall()};

ObjectPrimitive box_at(const Vector3d& size, const Vector3d& p) {
  ObjectPrimitive o;
  o.type = PrimitiveType::kCuboid;
  o.dimensions = size;
  o.X_WO = Isometry3d::Identity();
  o.X_WO.translation() = p;
  return o;
}

Isometry3d translated(const Isometry3d& X, const Vector3d& d) {
  Isometry3d Y = X;
  Y.translation() += d;
  return Y;
}

// X turned by `angle` about the world line through `point` along `axis`.
Isometry3d turned_about(const Isometry3d& X, const Vector3d& point, const Vector3d& axis,
                        double angle) {
  Isometry3d Y = X;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  Y.linear() = R * X.linear();
  Y.translation() = point + R * (X.translation() - point);
  return Y;
}

// A task and the pose to synthesize at.
struct Case {
  std::string name;
  HfvcTask task;
  Isometry3d X_WO;
};

Case make_case(std::string name, const ObjectPrimitive& object, double mass, const Isometry3d& X_WG,
               const Vector3d& p_OH, double patch, double yaw = 0.0) {
  Case c;
  c.name = std::move(name);
  c.task.object = object;
  c.task.mass = mass;
  EXPECT_TRUE(
      find_environment_contacts(object, object.X_WO, X_WG, kPlanes, {}, c.task.contacts).is_ok());
  c.task.p_OH = p_OH;
  c.task.n_OH = Vector3d::UnitY();
  c.task.X_WG = X_WG;
  c.task.hand_patch_half_size = patch;
  c.X_WO = turned_about(object.X_WO, object.X_WO.translation(), Vector3d::UnitZ(), yaw);
  return c;
}

// A 6 × 5 × 4.5 cm box pushed 5 cm along +y at its front face, on the floor only.
Case push_case(double patch, double yaw = 0.0, const Vector3d& p_OH = {-0.015, -0.025, -0.01}) {
  const ObjectPrimitive box = box_at({0.06, 0.05, 0.045}, {0, 0.05, 0.0225});
  return make_case("push", box, 0.2, translated(box.X_WO, {0, 0.05, 0}), p_OH, patch, yaw);
}

// A 5 × 5 × 10 cm box pushed high on its front face, tipped by 90° about its far bottom edge.
Case tip_case(double patch) {
  const ObjectPrimitive box = box_at({0.05, 0.05, 0.10}, {0, 0.04, 0.05});
  const Isometry3d X_WG = turned_about(box.X_WO, {0, 0.065, 0}, Vector3d::UnitX(), -M_PI / 2);
  return make_case("tip", box, 0.3, X_WG, {0, -0.025, 0.03}, patch);
}

// The box against the left wall, slid 5 cm along it (+y).
Case wall_slide_case(double patch, double yaw = 0.0) {
  const ObjectPrimitive box = box_at({0.06, 0.05, 0.045}, {-0.17, 0.05, 0.0225});
  return make_case("wall slide", box, 0.2, translated(box.X_WO, {0, 0.05, 0}),
                   {-0.015, -0.025, -0.01}, patch, yaw);
}

// The velocity of the object's point at p (W) under the object twist V (about p_WO).
Vector3d point_velocity(const Vector6d& V, const Vector3d& p, const Vector3d& p_WO) {
  return V.head<3>() + V.tail<3>().cross(p - p_WO);
}

bool orthonormal(const Matrix6d& T) {
  return (T * T.transpose() - Matrix6d::Identity()).cwiseAbs().maxCoeff() < 1e-9;
}

// ---------------------------------------------------------------- environment contacts and modes

TEST(HfvcShelf, BoxOnTheFloorTouchesAtItsFourBottomCorners) {
  const Vector3d size(0.06, 0.05, 0.045);
  // Resting 3 mm above the floor: still within contact_distance, projected onto the plane.
  for (double lift : {0.0, 0.003}) {
    const ObjectPrimitive box = box_at(size, {0.01, 0.05, 0.0225 + lift});
    std::vector<EnvironmentContact> contacts;
    ASSERT_TRUE(find_environment_contacts(box, box.X_WO, box.X_WO, kPlanes, {}, contacts).is_ok());
    ASSERT_EQ(contacts.size(), 4u);
    std::vector<int> seen(4, 0);
    for (const EnvironmentContact& c : contacts) {
      EXPECT_EQ(c.plane, 0);
      EXPECT_EQ(c.mode, ContactMode::kSticking);
      EXPECT_DOUBLE_EQ(c.mu, 0.5);
      EXPECT_TRUE(c.n_W.isApprox(Vector3d::UnitZ()));
      EXPECT_NEAR(std::abs(c.p_O.x()), 0.03, 1e-12);
      EXPECT_NEAR(std::abs(c.p_O.y()), 0.025, 1e-12);
      EXPECT_NEAR(c.p_O.z(), -0.0225, 1e-12);
      EXPECT_NEAR((c.p_W - Vector3d(0.01 + c.p_O.x(), 0.05 + c.p_O.y(), 0)).norm(), 0, 1e-12);
      ++seen[(c.p_O.x() > 0 ? 1 : 0) + (c.p_O.y() > 0 ? 2 : 0)];
    }
    EXPECT_EQ(seen, std::vector<int>(4, 1)) << "each bottom corner exactly once";
  }
  // 5 mm above: no contact at all.
  const ObjectPrimitive floating = box_at(size, {0, 0.05, 0.0275});
  std::vector<EnvironmentContact> none;
  ASSERT_TRUE(
      find_environment_contacts(floating, floating.X_WO, floating.X_WO, kPlanes, {}, none).is_ok());
  EXPECT_TRUE(none.empty());
}

TEST(HfvcShelf, ContactModesFollowTheMotion) {
  const Vector3d size(0.06, 0.05, 0.045);
  const ObjectPrimitive box = box_at(size, {0, 0.05, 0.0225});
  std::vector<EnvironmentContact> contacts;
  // (a) A translation along the floor: every corner slides along the motion.
  const Vector3d d(0.03, 0.04, 0);
  ASSERT_TRUE(
      find_environment_contacts(box, box.X_WO, translated(box.X_WO, d), kPlanes, {}, contacts)
          .is_ok());
  ASSERT_EQ(contacts.size(), 4u);
  for (const EnvironmentContact& c : contacts) {
    EXPECT_EQ(c.mode, ContactMode::kSliding);
    EXPECT_NEAR((c.slide_W - d.normalized()).norm(), 0, 1e-12);
  }
  // (b) A tip by 90° about the far bottom edge (y = 0.075): that edge's corners stick, the near
  // ones rise 5 cm and separate.
  const Isometry3d X_WG = turned_about(box.X_WO, {0, 0.075, 0}, Vector3d::UnitX(), -M_PI / 2);
  ASSERT_TRUE(find_environment_contacts(box, box.X_WO, X_WG, kPlanes, {}, contacts).is_ok());
  ASSERT_EQ(contacts.size(), 4u);
  for (const EnvironmentContact& c : contacts) {
    EXPECT_NEAR((X_WG * c.p_O).z(), c.p_O.y() > 0 ? 0.0 : 0.05, 1e-12);  // the truth
    EXPECT_EQ(c.mode, c.p_O.y() > 0 ? ContactMode::kSticking : ContactMode::kSeparating)
        << c.p_O.transpose();
  }
  // (c) Against the left wall: the wall touches the 4 corners at x = −0.03 with its friction;
  // sliding along the wall keeps them sliding, moving away from it separates them.
  const ObjectPrimitive at_wall = box_at(size, {-0.17, 0.05, 0.0225});
  ASSERT_TRUE(find_environment_contacts(at_wall, at_wall.X_WO,
                                        translated(at_wall.X_WO, {0, 0.05, 0}), kPlanes, {},
                                        contacts)
                  .is_ok());
  ASSERT_EQ(contacts.size(), 8u);
  int wall = 0;
  for (const EnvironmentContact& c : contacts) {
    const bool on_wall = c.plane == 1;
    wall += on_wall;
    EXPECT_DOUBLE_EQ(c.mu, on_wall ? 0.1 : 0.5);
    if (on_wall) {
      EXPECT_NEAR(c.p_O.x(), -0.03, 1e-12);
      EXPECT_NEAR(c.p_W.x(), -0.2, 1e-12);
      EXPECT_TRUE(c.n_W.isApprox(Vector3d::UnitX()));
    } else {
      EXPECT_NEAR(c.p_O.z(), -0.0225, 1e-12);
    }
    EXPECT_EQ(c.mode, ContactMode::kSliding);
    EXPECT_NEAR((c.slide_W - Vector3d::UnitY()).norm(), 0, 1e-12);
  }
  EXPECT_EQ(wall, 4);
  ASSERT_TRUE(find_environment_contacts(at_wall, at_wall.X_WO,
                                        translated(at_wall.X_WO, {0.02, 0, 0}), kPlanes, {},
                                        contacts)
                  .is_ok());
  ASSERT_EQ(contacts.size(), 8u);
  for (const EnvironmentContact& c : contacts) {
    EXPECT_EQ(c.mode, c.plane == 1 ? ContactMode::kSeparating : ContactMode::kSliding);
  }
}

TEST(HfvcShelf, StandingCylinderTouchesAtEightRimPoints) {
  ObjectPrimitive cyl = box_at({0.06, 0.06, 0.08}, {0, 0.05, 0.04});
  cyl.type = PrimitiveType::kCylinder;
  std::vector<EnvironmentContact> contacts;
  ASSERT_TRUE(find_environment_contacts(cyl, cyl.X_WO, cyl.X_WO, kPlanes, {}, contacts).is_ok());
  ASSERT_EQ(contacts.size(), 8u);
  for (const EnvironmentContact& c : contacts) {
    EXPECT_NEAR(c.p_O.head<2>().norm(), 0.03, 1e-12);
    EXPECT_NEAR(c.p_O.z(), -0.04, 1e-12);
    EXPECT_NEAR(c.p_W.z(), 0, 1e-12);
    EXPECT_EQ(c.mode, ContactMode::kSticking);
  }
  // Eight distinct points 45° apart: neighbours at the chord 2 r sin(22.5°).
  double min_gap = 1;
  for (std::size_t i = 0; i < 8; ++i)
    for (std::size_t j = i + 1; j < 8; ++j)
      min_gap = std::min(min_gap, (contacts[i].p_O - contacts[j].p_O).norm());
  EXPECT_NEAR(min_gap, 2 * 0.03 * std::sin(M_PI / 8), 1e-12);
}

// A cylinder (r 3.4 cm, h 10 cm) tipped 20° about x and turned 22.5° about its own axis, resting
// on its rim: its support point is the analytic one, c − (h/2)·sign(n·a)·a − r·n⊥/|n⊥| with n⊥
// the floor normal's part across the axis, and it is the only floor contact. The eight fixed rim
// points miss it (the nearest lies 22.5° away, r(1 − cos 22.5°)·sin 20° = 0.9 mm higher, as one of
// two points either side).
TEST(HfvcShelf, TippedCylinderTouchesAtItsExactSupportPoint) {
  const double r = 0.034, h = 0.10, tilt = 20 * M_PI / 180;
  ObjectPrimitive cyl;
  cyl.type = PrimitiveType::kCylinder;
  cyl.dimensions = Vector3d(2 * r, 2 * r, h);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(tilt, Vector3d::UnitX()).toRotationMatrix() *
                            Eigen::AngleAxisd(M_PI / 8, Vector3d::UnitZ()).toRotationMatrix();
  const Vector3d a = R.col(2), n = Vector3d::UnitZ();
  const Vector3d across = (n - n.dot(a) * a).normalized();
  // The centre's height puts the analytic support point on the floor.
  const double height = 0.5 * h * std::abs(n.dot(a)) + r * (n - n.dot(a) * a).norm();
  cyl.X_WO = Isometry3d::Identity();
  cyl.X_WO.linear() = R;
  cyl.X_WO.translation() = Vector3d(0, 0.08, height);
  const Vector3d support = cyl.X_WO.translation() - 0.5 * h * a - r * across;
  ASSERT_NEAR(support.z(), 0.0, 1e-12);

  std::vector<EnvironmentContact> contacts;
  ContactModeOptions tight;
  tight.contact_distance = 5e-4;  // the fixed rim points are 0.9 mm above the floor
  ASSERT_TRUE(
      find_environment_contacts(cyl, cyl.X_WO, cyl.X_WO, {kPlanes.data(), 1}, tight, contacts)
          .is_ok());
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_LT((contacts[0].p_W - support).norm(), 1e-12);
  EXPECT_LT((cyl.X_WO * contacts[0].p_O - support).norm(), 1e-12);
  EXPECT_EQ(contacts[0].mode, ContactMode::kSticking);

  tight.exact_cylinder_support = false;
  ASSERT_TRUE(
      find_environment_contacts(cyl, cyl.X_WO, cyl.X_WO, {kPlanes.data(), 1}, tight, contacts)
          .is_ok());
  EXPECT_TRUE(contacts.empty());

  // Lying on its side, it touches along a line: one point on each rim, both on the floor.
  cyl.X_WO.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.3, Vector3d::UnitZ()).toRotationMatrix();
  cyl.X_WO.translation() = Vector3d(0, 0.08, r);
  ASSERT_TRUE(find_environment_contacts(cyl, cyl.X_WO, cyl.X_WO, {kPlanes.data(), 1}, {}, contacts)
                  .is_ok());
  ASSERT_EQ(contacts.size(), 2u);
  for (const EnvironmentContact& c : contacts) {
    EXPECT_NEAR((cyl.X_WO * c.p_O).z(), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(c.p_O.z()), 0.5 * h, 1e-12);
  }
}

TEST(HfvcShelf, EnvironmentContactsRejectBadInput) {
  const ObjectPrimitive box = box_at({0.06, 0.05, 0.045}, {0, 0.05, 0.0225});
  std::vector<EnvironmentContact> contacts(3);
  Isometry3d bad = box.X_WO;
  bad.translation().x() = kNaN;
  logs::Status s = find_environment_contacts(box, bad, box.X_WO, kPlanes, {}, contacts);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("non-finite"), std::string::npos) << s.message();
  EXPECT_TRUE(contacts.empty());
  s = find_environment_contacts(box, box.X_WO, bad, kPlanes, {}, contacts);
  EXPECT_NE(s.message().find("non-finite"), std::string::npos) << s.message();
  s = find_environment_contacts(box, box.X_WO, box.X_WO, {}, {}, contacts);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("no environment planes"), std::string::npos) << s.message();
}

TEST(HfvcShelf, ContactPositionSticksOrSlidesWithTheObject) {
  EnvironmentContact floor;
  floor.p_O = Vector3d(0.03, -0.025, -0.0225);
  floor.p_W = Vector3d(0.03, 0.025, 0);
  EnvironmentContact wall;
  wall.p_O = Vector3d(-0.03, 0.01, 0.02);
  wall.p_W = Vector3d(-0.2, 0.06, 0.0425);
  wall.n_W = Vector3d::UnitX();
  Isometry3d X_WO = Isometry3d::Identity();
  X_WO.linear() = (Eigen::AngleAxisd(0.3, Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(0.1, Vector3d(1, 1, 0).normalized()))
                      .toRotationMatrix();
  X_WO.translation() = Vector3d(0.05, 0.12, 0.03);
  for (ContactMode mode : {ContactMode::kSticking, ContactMode::kSeparating}) {
    floor.mode = wall.mode = mode;
    EXPECT_EQ(contact_position(floor, X_WO), floor.p_W) << contact_mode_name(mode);
    EXPECT_EQ(contact_position(wall, X_WO), wall.p_W) << contact_mode_name(mode);
  }
  floor.mode = wall.mode = ContactMode::kSliding;
  const Vector3d pf = X_WO.linear() * floor.p_O + X_WO.translation();
  const Vector3d pw = X_WO.linear() * wall.p_O + X_WO.translation();
  EXPECT_NEAR((contact_position(floor, X_WO) - Vector3d(pf.x(), pf.y(), 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((contact_position(wall, X_WO) - Vector3d(-0.2, pw.y(), pw.z())).norm(), 0, 1e-15);
}

// ---------------------------------------------------------------- velocity step

// Step 1 solved independently: min (x − x_d)ᵀ W (x − x_d) s.t. A x = 0, with x = W^−½ z the
// projection of z_d off the row space of A W^−½ (a pivoted QR, not the library's SVD).
struct VelocityTruth {
  Vector6d V_WO, V_WH;
};

VelocityTruth velocity_truth(const Case& c, const HfvcOptions& o) {
  const Vector3d p_WO = c.X_WO.translation();
  Vector6d v_des;
  v_des.head<3>() = c.task.X_WG.translation() - p_WO;
  const Eigen::AngleAxisd aa(c.task.X_WG.linear() * c.X_WO.linear().transpose());
  v_des.tail<3>() = aa.axis() * aa.angle();
  // Rows: v + ω × r at each contact point, 3 for sticking, the normal for sliding.
  auto rows_at = [&](const Vector3d& p) {
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>().setIdentity();
    for (int k = 0; k < 3; ++k) J.col(3 + k) = Vector3d::Unit(k).cross(p - p_WO);
    return J;
  };
  std::vector<Eigen::RowVectorXd> rows;
  auto add = [&](const Eigen::Matrix<double, 1, 6>& object, int hand_column) {
    rows.push_back(Eigen::RowVectorXd::Zero(12));
    rows.back().head<6>() = object;
    if (hand_column >= 0) rows.back()(6 + hand_column) = -1;
  };
  for (const EnvironmentContact& e : c.task.contacts) {
    if (e.mode == ContactMode::kSeparating) continue;
    Vector3d p = e.p_W;
    if (e.mode == ContactMode::kSliding)
      p = c.X_WO * e.p_O - e.n_W * e.n_W.dot(c.X_WO * e.p_O - e.p_W);
    const Eigen::Matrix<double, 3, 6> J = rows_at(p);
    if (e.mode == ContactMode::kSliding) add(e.n_W.transpose() * J, -1);
    for (int k = 0; k < 3 && e.mode == ContactMode::kSticking; ++k) add(J.row(k), -1);
  }
  // The hand's linear velocity is the object point's; with a patch its angular the object's.
  const Eigen::Matrix<double, 3, 6> J_h = rows_at(p_WO + c.X_WO.linear() * c.task.p_OH);
  for (int k = 0; k < 3; ++k) add(J_h.row(k), k);
  for (int k = 3; k < 6 && c.task.hand_patch_half_size > 0; ++k)
    add(Vector6d::Unit(k).transpose(), k);
  Eigen::MatrixXd A(rows.size(), 12);
  for (std::size_t i = 0; i < rows.size(); ++i) A.row(i) = rows[i];
  const double L2 = 0.25 * c.task.object.dimensions.squaredNorm();
  VectorXd w(12);
  w << 1, 1, 1, L2, L2, L2, VectorXd::Constant(6, o.hand_regularisation);
  const VectorXd w_half_inv = w.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd At = (A * w_half_inv.asDiagonal()).transpose();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(At);
  qr.setThreshold(1e-10);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(12, 12);
  const Eigen::MatrixXd Qr = Q.leftCols(qr.rank());
  VectorXd z = VectorXd::Zero(12);
  z.head<6>() = v_des.cwiseProduct(w.head<6>().cwiseSqrt());
  z -= Qr * (Qr.transpose() * z);
  const VectorXd x = w_half_inv.cwiseProduct(z);
  // Scale: the hand's speed limits, ramped down near the subgoal.
  const double ramp =
      std::min(1.0, std::max(v_des.head<3>().norm() / o.slow_distance, aa.angle() / o.slow_angle));
  double s = std::numeric_limits<double>::infinity();
  if (x.segment<3>(6).norm() > 1e-12) s = o.max_hand_speed / x.segment<3>(6).norm();
  if (x.tail<3>().norm() > 1e-12) s = std::min(s, o.max_hand_angular_speed / x.tail<3>().norm());
  s = std::isfinite(s) ? s * ramp : 0.0;
  return {s * x.head<6>(), s * x.tail<6>()};
}

std::vector<Case> velocity_cases() {
  std::vector<Case> cases;
  for (double patch : {0.0, 0.01}) {
    cases.push_back(push_case(patch, 0.05));
    cases.push_back(tip_case(patch));
    cases.push_back(wall_slide_case(patch, 0.02));
  }
  return cases;
}

double relative(const Vector6d& a, const Vector6d& b) {
  return (a - b).norm() / std::max(1e-12, std::max(a.norm(), b.norm()));
}

TEST(HfvcShelf, VelocityStepAgreesWithIpoptAndAThirdSolver) {
  HfvcOptions by_ipopt;
  by_ipopt.velocity_step_by_ipopt = true;
  for (const Case& c : velocity_cases()) {
    SCOPED_TRACE(c.name + " patch " + std::to_string(c.task.hand_patch_half_size));
    HfvcSynthesizer closed, ipopt(by_ipopt);
    ASSERT_TRUE(closed.set_task(c.task).is_ok());
    ASSERT_TRUE(ipopt.set_task(c.task).is_ok());
    HfvcCommand cmd_a, cmd_b;
    HfvcStepReport a, b;
    const logs::Status sa = closed.synthesize(c.X_WO, cmd_a, a);
    (void)ipopt.synthesize(c.X_WO, cmd_b, b);  // the force step's outcome is not at issue here
    ASSERT_GT(a.V_WH.norm(), 1e-3) << sa.message();
    EXPECT_LT(relative(a.V_WO, b.V_WO), 1e-6);
    EXPECT_LT(relative(a.V_WH, b.V_WH), 1e-6);
    const VelocityTruth truth = velocity_truth(c, closed.options());
    EXPECT_LT(relative(a.V_WO, truth.V_WO), 1e-6) << a.V_WO.transpose() << "\n"
                                                  << truth.V_WO.transpose();
    EXPECT_LT(relative(a.V_WH, truth.V_WH), 1e-6);
    // The mode's constraints, each checked on its own.
    const Vector3d p_WO = c.X_WO.translation();
    const double tol = 1e-9 * a.V_WO.norm();
    for (const EnvironmentContact& e : closed.contacts()) {
      const Vector3d v = point_velocity(a.V_WO, contact_position(e, c.X_WO), p_WO);
      if (e.mode == ContactMode::kSticking) {
        EXPECT_LT(v.norm(), tol);
      }
      if (e.mode == ContactMode::kSliding) {
        EXPECT_LT(std::abs(v.dot(e.n_W)), tol);
      }
    }
    const Vector3d p_WH = p_WO + c.X_WO.linear() * c.task.p_OH;
    EXPECT_LT((a.V_WH.head<3>() - point_velocity(a.V_WO, p_WH, p_WO)).norm(), tol);
    if (c.task.hand_patch_half_size > 0) {
      EXPECT_LT((a.V_WH.tail<3>() - a.V_WO.tail<3>()).norm(), tol);
    }
  }
}

TEST(HfvcShelf, HandAloneMovesTheObjectAsDesired) {
  for (double patch : {0.0, 0.01}) {
    Case c = push_case(patch, 0.2);
    c.task.contacts.clear();
    HfvcSynthesizer synthesizer;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    (void)synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_GT(report.scale, 0);
    // Unconstrained but for ε‖v_h‖², v_h = J v_o: v_o = (W + ε JᵀJ)⁻¹ W v_des.
    const Vector6d unscaled = report.V_WO / report.scale;
    const double L2 = 0.25 * c.task.object.dimensions.squaredNorm(), eps = 1e-4;
    const Vector3d r = c.X_WO.linear() * c.task.p_OH;
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
    J.topLeftCorner<3, 3>().setIdentity();
    for (int k = 0; k < 3; ++k) J.block<3, 1>(0, 3 + k) = Vector3d::Unit(k).cross(r);
    J.bottomRightCorner<3, 3>().setIdentity();  // the hand's angular: the object's or free
    if (patch == 0) J.bottomRows<3>().setZero();
    Vector6d w;
    w << 1, 1, 1, L2, L2, L2;
    const Matrix6d M = Matrix6d(w.asDiagonal()) + eps * J.transpose() * J;
    const Vector6d expected = M.ldlt().solve(w.cwiseProduct(report.V_WO_desired));
    EXPECT_LT(relative(unscaled, expected), 1e-6);
    EXPECT_GT(unscaled.normalized().dot(report.V_WO_desired.normalized()), 0.99);
    EXPECT_LT(relative(report.V_WO, velocity_truth(c, synthesizer.options()).V_WO), 1e-6);
  }
}

TEST(HfvcShelf, HandSpeedScalesAndRampsDownNearTheGoal) {
  const HfvcOptions o;
  Case c = push_case(0.01);
  for (double distance : {0.05, 0.02, 0.005, 0.002, 0.0}) {
    SCOPED_TRACE(distance);
    c.task.X_WG = translated(c.task.object.X_WO, {0, distance, 0});
    HfvcSynthesizer synthesizer;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    (void)synthesizer.synthesize(c.X_WO, command, report);
    EXPECT_NEAR(report.position_error, distance, 1e-12);
    const double expected = o.max_hand_speed * std::min(1.0, distance / o.slow_distance);
    EXPECT_NEAR(report.V_WH.head<3>().norm(), expected, 1e-9);
    if (distance > 0) {
      EXPECT_NEAR(report.V_WH.normalized().dot(Vector6d::Unit(1)), 1, 1e-6);  // ε turns it a hair
    } else {
      EXPECT_EQ(report.V_WH, Vector6d::Zero());
      EXPECT_EQ(report.V_WO, Vector6d::Zero());
      EXPECT_EQ(command.desired_twist(), Vector6d::Zero());
    }
  }
  // A pure turn in place is limited by the angular speed instead.
  c.task.contacts.clear();
  c.task.X_WG =
      turned_about(c.task.object.X_WO, c.task.object.X_WO.translation(), Vector3d::UnitZ(), 1.0);
  HfvcSynthesizer synthesizer;
  ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
  HfvcCommand command;
  HfvcStepReport report;
  (void)synthesizer.synthesize(c.task.object.X_WO, command, report);
  EXPECT_NEAR(std::max(report.V_WH.head<3>().norm() / o.max_hand_speed,
                       report.V_WH.tail<3>().norm() / o.max_hand_angular_speed),
              1.0, 1e-9);
}

// ---------------------------------------------------------------- force direction and magnitude

TEST(HfvcShelf, PushingAlongTheNormalIsPureVelocityControl) {
  const Case c = push_case(0.0, 0.0, {0, -0.025, 0});
  HfvcSynthesizer synthesizer;
  ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
  HfvcCommand command;
  HfvcStepReport report;
  const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(command.n_velocity, 6);
  EXPECT_EQ(report.n_force, 0);
  EXPECT_LT((command.desired_twist() - report.V_WH).norm(), 1e-12);
  EXPECT_LT((report.V_WH - 0.05 * Vector6d::Unit(1)).norm(), 1e-9);
}

// Checks a force-controlled step's command and its force answer against mechanics alone.
void check_force_step(const Case& c, const HfvcSynthesizer& synthesizer, const HfvcCommand& command,
                      const HfvcStepReport& report) {
  const HfvcOptions& o = synthesizer.options();
  // Direction: the normal's part orthogonal to the hand twist; T orthonormal, velocity rows
  // reproducing the twist.
  ASSERT_EQ(command.n_velocity, 5);
  ASSERT_EQ(report.n_force, 1);
  EXPECT_TRUE(orthonormal(command.T));
  EXPECT_LT((command.T.row(5).transpose() - report.force_direction).norm(), 1e-12);
  EXPECT_LT(std::abs(report.force_direction.dot(report.V_WH)), 1e-9);
  EXPECT_LT((command.T.topRows<5>().transpose() * command.eta.head<5>() - report.V_WH).norm(),
            1e-9);
  // A pure force: the normal less its part along the hand's linear velocity.
  const Vector3d n_W = c.X_WO.linear() * c.task.n_OH, v = report.V_WH.head<3>().normalized();
  Vector6d direction = Vector6d::Zero();
  direction.head<3>() = (n_W - n_W.dot(v) * v).normalized();
  EXPECT_LT((report.force_direction - direction).norm(), 1e-9);
  EXPECT_EQ(command.eta(5), report.force_magnitude);
  // The force QP's own optimality.
  EXPECT_LT(report.kkt_stationarity, 1e-6);
  EXPECT_LT(report.max_violation, 1e-6);
  // Forces: the non-separating environment contacts in order, then the hand's point(s).
  std::vector<const EnvironmentContact*> active;
  for (const EnvironmentContact& e : synthesizer.contacts())
    if (e.mode != ContactMode::kSeparating) active.push_back(&e);
  const bool patch = c.task.hand_patch_half_size > 0;
  const int np = patch ? 4 : 1;
  ASSERT_EQ(report.lambda.size(), 3 * static_cast<int>(active.size() + np));
  const Vector3d p_WO = c.X_WO.translation();
  Vector3d force(0, 0, -c.task.mass * o.gravity), torque = Vector3d::Zero();
  for (std::size_t i = 0; i < active.size(); ++i) {
    const EnvironmentContact& e = *active[i];
    const Vector3d f = report.lambda.segment<3>(3 * i), p = contact_position(e, c.X_WO);
    const double fn = f.dot(e.n_W);
    const Vector3d ft = f - fn * e.n_W;
    EXPECT_GE(fn, -1e-9);
    if (e.mode == ContactMode::kSticking) {
      EXPECT_LE(ft.norm(), e.mu * fn + 1e-6);
    } else {
      Vector3d slip = point_velocity(report.V_WO, p, p_WO);
      slip -= e.n_W * e.n_W.dot(slip);
      const Vector3d s = slip.norm() > 1e-6 ? slip.normalized() : e.slide_W;
      EXPECT_LT((ft + e.mu * fn * s).norm(), 1e-6) << "sliding force off the cone's edge";
    }
    force += f;
    torque += (p - p_WO).cross(f);
  }
  const Vector3d n_h = c.X_WO.linear() * c.task.n_OH, r_h = c.X_WO.linear() * c.task.p_OH;
  double hand_normal = 0;
  Vector3d hand_force = Vector3d::Zero();
  for (int j = 0; j < np; ++j) {
    const Vector3d f = report.lambda.segment<3>(3 * (active.size() + j));
    const double fn = f.dot(n_h);
    EXPECT_GE(fn, -1e-9);
    EXPECT_LE((f - fn * n_h).norm(), o.hand_friction * fn + 1e-6);
    hand_normal += fn;
    hand_force += f;
  }
  EXPECT_GE(hand_normal, o.min_hand_normal_force - 1e-6);
  force += hand_force;
  // Balance: Σλ + m g = m a, a (scaled by the object's size) in the cone around V_WO.
  const Vector3d d = c.task.object.dimensions;
  const double m = c.task.mass, L = 0.5 * d.norm();
  const Eigen::Vector3d I_O = m / 12.0 *
                              Vector3d(d.y() * d.y() + d.z() * d.z(), d.x() * d.x() + d.z() * d.z(),
                                       d.x() * d.x() + d.y() * d.y());
  const Eigen::Matrix3d I_W = c.X_WO.linear() * I_O.asDiagonal() * c.X_WO.linear().transpose();
  EXPECT_LT((force / m).norm(), 11 * o.max_acceleration + 1e-6);
  // A pure force direction: its magnitude is the hand's total force along it.
  EXPECT_NEAR(report.force_magnitude, direction.head<3>().dot(hand_force), 1e-9);
  if (patch) return;  // the patch corners' places depend on the library's tangent basis
  torque += r_h.cross(hand_force);
  // The acceleration's part outside the (circular) cone, back in N and N·m: within the
  // library's balance tolerance 1e-3.
  Vector6d y, u;
  y << force / m, L * I_W.inverse() * torque;
  u << report.V_WO.head<3>(), L * report.V_WO.tail<3>();
  const double theta = std::acos(std::clamp(y.normalized().dot(u.normalized()), -1.0, 1.0));
  const double beta = o.acceleration_cone;
  Vector6d inside = y;
  if (theta >= beta + M_PI / 2 || u.norm() < 1e-9) {
    inside.setZero();
  } else if (theta > beta) {
    const Vector6d e1 = u.normalized(), e2 = (y - y.dot(e1) * e1).normalized();
    inside = y.norm() * std::cos(theta - beta) * (std::cos(beta) * e1 + std::sin(beta) * e2);
  }
  const Vector6d outside = y - inside;
  EXPECT_LT((m * outside.head<3>()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((I_W * outside.tail<3>() / L).cwiseAbs().maxCoeff(), 1e-3)
      << "acceleration " << y.transpose() << " outside the cone around " << u.transpose();
}

TEST(HfvcShelf, TippingForceStepBalancesTheObject) {
  for (double patch : {0.0, 0.01}) {
    SCOPED_TRACE(patch);
    const Case c = tip_case(patch);
    HfvcSynthesizer synthesizer;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_TRUE(s.is_ok()) << s.message() << " / " << report.solver_status;
    EXPECT_FALSE(report.force_infeasible);
    check_force_step(c, synthesizer, command, report);
  }
}

// Sliding along the wall (and the floor) while the hand, on the right face, presses the box into
// the wall and drags it by friction: the hand's velocity is across its normal.
std::vector<Case> sliding_force_cases() {
  std::vector<Case> cases;
  for (double patch : {0.0, 0.01}) {
    Case press = wall_slide_case(patch);
    press.name = "wall press";
    press.task.p_OH = Vector3d(0.03, 0, 0);
    press.task.n_OH = -Vector3d::UnitX();
    cases.push_back(press);
  }
  return cases;
}

TEST(HfvcShelf, SlidingForceStepsOpposeTheSlip) {
  for (const Case& c : sliding_force_cases()) {
    SCOPED_TRACE(c.name + " patch " + std::to_string(c.task.hand_patch_half_size));
    int sliding = 0;
    for (const EnvironmentContact& e : c.task.contacts) sliding += e.mode == ContactMode::kSliding;
    EXPECT_GE(sliding, 4);
    HfvcSynthesizer synthesizer;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    if (!s.is_ok()) {
      ADD_FAILURE() << s.message();
      continue;
    }
    check_force_step(c, synthesizer, command, report);
    EXPECT_GT(report.force_magnitude, 0);  // pressing into the wall
  }
}

// The largest tangential-to-normal ratio among the hand's corner forces (the last four 3-vectors
// of report.lambda for a patch), about the hand's normal n_W (into the object).
double hand_friction_use(const HfvcStepReport& report, const Vector3d& n_W, int points) {
  double worst = 0;
  for (int k = 0; k < points; ++k) {
    const Vector3d f = report.lambda.segment<3>(report.lambda.size() - 3 * (points - k));
    const double normal = f.dot(n_W);
    const double tangential = (f - normal * n_W).norm();
    worst = std::max(worst, normal > 1e-9 ? tangential / normal : (tangential > 1e-9 ? 1e9 : 0));
  }
  return worst;
}

// The hand drags the box along the wall by friction. Minimising the hand's force puts its corner
// forces on the edge of the (inscribed) friction pyramid; with a margin m every corner stays within
// μ(1 − m) of its normal force, so an unmodelled torque or a noisy normal does not make it slip.
TEST(HfvcShelf, HandFrictionMarginKeepsTheCornersInsideTheirCones) {
  Case c = sliding_force_cases()[1];  // the patch
  ASSERT_GT(c.task.hand_patch_half_size, 0);
  const Vector3d n_W = c.X_WO.linear() * c.task.n_OH;
  double use[2] = {0, 0};
  const double margins[2] = {0.0, 0.3};
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(margins[i]);
    HfvcOptions o;
    o.hand_friction_margin = margins[i];
    HfvcSynthesizer synthesizer(o);
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_TRUE(s.is_ok()) << s.message();
    use[i] = hand_friction_use(report, n_W, 4);
    EXPECT_LE(use[i], o.hand_friction * (1 - margins[i]) + 1e-6);
    check_force_step(c, synthesizer, command, report);
  }
  // Without a margin the drag does use the cone's edge: the margin is what moved it inside.
  EXPECT_GT(use[0], 0.85 * HfvcOptions{}.hand_friction);
  EXPECT_LT(use[1], use[0] - 0.2);
}

// The hand's normal-force floor scales with the object's weight, from the options or, for one
// skill, from its task: the tipping box is pressed with at least m g when asked, and the task's
// share overrides the options'.
TEST(HfvcShelf, HandNormalFloorScalesWithTheObjectsWeight) {
  const Case base = tip_case(0.0);
  const Vector3d n_W = base.X_WO.linear() * base.task.n_OH;
  const double weight = base.task.mass * HfvcOptions{}.gravity;
  struct Setting {
    double options_share, task_share, expected_floor;
  };
  const Setting settings[] = {{0.0, -1.0, HfvcOptions{}.min_hand_normal_force},
                              {1.0, -1.0, weight},
                              {0.0, 1.0, weight},
                              {1.0, 0.0, HfvcOptions{}.min_hand_normal_force}};
  ASSERT_GT(weight, 2 * HfvcOptions{}.min_hand_normal_force);
  for (const Setting& setting : settings) {
    SCOPED_TRACE(testing::Message() << setting.options_share << " " << setting.task_share);
    HfvcOptions o;
    o.hand_normal_force_per_weight = setting.options_share;
    Case c = base;
    c.task.hand_normal_force_per_weight = setting.task_share;
    HfvcSynthesizer synthesizer(o);
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    EXPECT_NEAR(synthesizer.hand_normal_force_floor(), setting.expected_floor, 1e-12);
    HfvcCommand command;
    HfvcStepReport report;
    // The floor is a hard constraint: it holds in the least-violating answer too.
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_TRUE(s.is_ok() || report.force_infeasible) << s.message();
    ASSERT_GT(report.lambda.size(), 0);
    const int points = c.task.hand_patch_half_size > 0 ? 4 : 1;
    double normal = 0;
    for (int k = 0; k < points; ++k)
      normal += report.lambda.segment<3>(report.lambda.size() - 3 * (points - k)).dot(n_W);
    EXPECT_GE(normal, setting.expected_floor - 1e-6);
  }
}

// Two cases no force balances: a 1 kN frictionless push sideways (the floor's friction and the
// bounded accelerations take a few newtons); dragging the box sideways (+x) by friction at a
// point on its front face, where the hand's tangential force turns the box about z unless the
// floor's pressure sits on the front edge, while gravity needs it under the centre.
TEST(HfvcShelf, InfeasibleForceStepIsReported) {
  HfvcOptions strong;
  strong.hand_friction = 0;
  strong.min_hand_normal_force = 1000;
  Case drag = push_case(0.0, 0.0, {0, -0.025, 0});
  drag.task.X_WG = translated(drag.task.object.X_WO, {0.03, 0, 0});
  ASSERT_TRUE(find_environment_contacts(drag.task.object, drag.task.object.X_WO, drag.task.X_WG,
                                        kPlanes, {}, drag.task.contacts)
                  .is_ok());
  const std::pair<Case, HfvcOptions> cases[] = {{tip_case(0.0), strong}, {drag, HfvcOptions{}}};
  for (const auto& [c, o] : cases) {
    SCOPED_TRACE(c.name);
    HfvcSynthesizer synthesizer(o);
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_FALSE(s.is_ok());
    EXPECT_NE(s.message().find("force QP"), std::string::npos) << s.message();
    EXPECT_NE(report.solver_status.find("infeasible"), std::string::npos) << report.solver_status;
    EXPECT_TRUE(report.force_infeasible) << report.solver_status;
    // Still a valid command: the least-violating force along the chosen direction.
    // (The implementation commands the least-violating force; the header promises pure velocity
    // control: either is a valid command, consistent with the report.)
    EXPECT_TRUE(orthonormal(command.T));
    EXPECT_TRUE(command.eta.allFinite());
    EXPECT_LT((command.desired_twist() - report.V_WH).norm(), 1e-9);
    if (command.n_velocity == 5) {
      EXPECT_EQ(command.eta(5), report.force_magnitude);
      EXPECT_LT((command.T.row(5).transpose() - report.force_direction).norm(), 1e-12);
    } else {
      EXPECT_EQ(command.n_velocity, 6);
    }
  }
}

// ---------------------------------------------------------------- the split

// The minimal split of a box sliding on the floor, pushed at its front face: the floor's four
// sliding rows leave it x, y and yaw, so the hand is velocity-controlled along exactly the hand
// twists of those three motions and force-controlled in the rest (z and the two tilts); the
// commanded wrench is the force QP's hand wrench projected on the force directions.
TEST(HfvcShelf, MinimalSplitControlsVelocityAlongTheFreeMotionsOnly) {
  for (double patch : {0.0, 0.01}) {
    SCOPED_TRACE(patch);
    Case c = push_case(patch, 0.0, {-0.015, -0.025, -0.01});
    c.task.split = HfvcSplit::kMinimal;
    HfvcSynthesizer synthesizer;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    const logs::Status s = synthesizer.synthesize(c.X_WO, command, report);
    ASSERT_TRUE(s.is_ok() || report.force_infeasible) << s.message();
    ASSERT_EQ(command.n_velocity, 3);
    EXPECT_EQ(report.n_force, 3);
    EXPECT_TRUE(orthonormal(command.T));
    // The free motions' hand twists about the contact point: x, y and a turn about z.
    const Vector3d r = c.X_WO.linear() * c.task.p_OH;
    std::vector<Vector6d> free(3, Vector6d::Zero());
    free[0](0) = 1;
    free[1](1) = 1;
    free[2].head<3>() = Vector3d::UnitZ().cross(r);
    free[2](5) = 1;
    const auto Tv = command.T.topRows(3), Tf = command.T.bottomRows(3);
    for (const Vector6d& u : free) {
      EXPECT_LT((Tv.transpose() * (Tv * u) - u).norm(), 1e-9 * u.norm());
      EXPECT_LT((Tf * u).norm(), 1e-9 * u.norm());
    }
    EXPECT_LT((command.desired_twist() - report.V_WH).norm(), 1e-12);
    EXPECT_LT((command.desired_wrench() - Tf.transpose() * (Tf * report.hand_wrench)).norm(),
              1e-12);
    // The maximal split of the same step: 5 + 1, or 6 when the normal is along the motion.
    c.task.split = HfvcSplit::kMaximal;
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    (void)synthesizer.synthesize(c.X_WO, command, report);
    EXPECT_GE(command.n_velocity, 5);
  }
}

// With nothing to touch the box is free: velocity control in all six directions, no force step.
TEST(HfvcShelf, MinimalSplitOfAFreeObjectIsPureVelocityControl) {
  Case c = push_case(0.01);
  c.task.contacts.clear();
  c.task.split = HfvcSplit::kMinimal;
  HfvcSynthesizer synthesizer;
  ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
  HfvcCommand command;
  HfvcStepReport report;
  ASSERT_TRUE(synthesizer.synthesize(c.X_WO, command, report).is_ok());
  EXPECT_EQ(command.n_velocity, 6);
  EXPECT_EQ(report.n_force, 0);
  EXPECT_EQ(report.iterations, 0);
  EXPECT_LT((command.desired_twist() - report.V_WH).norm(), 1e-12);
}

// ---------------------------------------------------------------- contacts found at every step

// A box sliding along the left wall has turned 5° away from it about its back corner, so its
// front wall corners have left the wall by 4.4 mm. Holding the contacts found when it was flush
// (two-sided sliding rows at all four wall corners) forbids the turn back; contacts found again
// at the current pose keep the back corners only, and the commanded twist turns the box back
// towards the subgoal's yaw while it slides.
TEST(HfvcShelf, ContactsFoundAgainLetTheObjectTurnBackToAWall) {
  const Case flush = wall_slide_case(0.01);
  const double yaw = 5 * M_PI / 180;
  const Vector3d corner = flush.task.object.X_WO * Vector3d(-0.03, 0.025, -0.0225);
  const Isometry3d X_WO = turned_about(flush.task.object.X_WO, corner, Vector3d::UnitZ(), -yaw);
  int at_wall = 0;
  for (const EnvironmentContact& e : flush.task.contacts) at_wall += e.plane == 1;
  ASSERT_EQ(at_wall, 4);

  HfvcTask fixed = flush.task, found = flush.task;
  found.planes = kPlanes;
  for (HfvcTask* task : {&fixed, &found}) task->split = HfvcSplit::kMinimal;
  HfvcSynthesizer a, b;
  ASSERT_TRUE(a.set_task(fixed).is_ok());
  ASSERT_TRUE(b.set_task(found).is_ok());
  HfvcCommand command;
  HfvcStepReport held, again;
  (void)a.synthesize(X_WO, command, held);
  (void)b.synthesize(X_WO, command, again);
  // The desired twist turns the box back (+z) as it slides (+y).
  ASSERT_GT(again.V_WO_desired(5), 0.05);
  EXPECT_LT(std::abs(held.V_WO(5)), 1e-9);
  EXPECT_GT(again.V_WO(5), 0.8 * again.scale * again.V_WO_desired(5));
  EXPECT_GT(again.V_WO(1), 0);
  at_wall = 0;
  for (const EnvironmentContact& e : b.contacts()) {
    if (e.plane != 1) continue;
    ++at_wall;
    EXPECT_LT((X_WO * e.p_O - corner).head<2>().norm(), 1e-9);  // the back corners only
  }
  EXPECT_EQ(at_wall, 2);
}

// Two contacts a millimetre apart on planes 0.2° apart (a wall seen twice, or a corner near the
// seam of two boards) give two rows whose difference is noise. As two constraints they tie the
// turn to the slide by that noise (here the wrong way round); as one (rank tolerance 10⁻²) the
// box slides and turns towards the subgoal.
TEST(HfvcShelf, NearlyCoincidentRowsAreOneConstraint) {
  Case c = wall_slide_case(0.01);
  c.task.X_WG = turned_about(c.task.X_WG, c.task.X_WG.translation(), Vector3d::UnitZ(), 0.3);
  c.task.contacts.clear();
  for (const Vector3d& p_O : {Vector3d(-0.03, -0.025, -0.0225), Vector3d(0.03, -0.025, -0.0225),
                              Vector3d(-0.03, 0.025, -0.0225), Vector3d(0.03, 0.025, -0.0225)}) {
    EnvironmentContact e;
    e.p_O = p_O;
    e.p_W = c.task.object.X_WO * p_O;
    e.n_W = Vector3d::UnitZ();
    e.mode = ContactMode::kSliding;
    e.slide_W = Vector3d::UnitY();
    c.task.contacts.push_back(e);
  }
  EnvironmentContact wall = c.task.contacts[0];
  wall.n_W = Vector3d::UnitX();
  c.task.contacts.push_back(wall);
  wall.p_O.y() += 0.001;
  wall.p_W.y() += 0.001;
  const double tilt = -0.2 * M_PI / 180;
  wall.n_W = Vector3d(std::cos(tilt), std::sin(tilt), 0);
  c.task.contacts.push_back(wall);
  for (double tolerance : {1e-10, 1e-2}) {
    SCOPED_TRACE(tolerance);
    HfvcOptions o;
    o.rank_tolerance = tolerance;
    HfvcSynthesizer synthesizer(o);
    ASSERT_TRUE(synthesizer.set_task(c.task).is_ok());
    HfvcCommand command;
    HfvcStepReport report;
    (void)synthesizer.synthesize(c.X_WO, command, report);
    const double turn = report.V_WO(5) / report.V_WO_desired(5) / report.scale;
    const double slide = report.V_WO(1) / report.V_WO_desired(1) / report.scale;
    EXPECT_NEAR(slide, 1.0, 0.1);
    if (tolerance < 1e-6) {
      EXPECT_LT(turn, 0.0);  // bent the wrong way by the noise between the rows
    } else {
      EXPECT_GT(turn, 0.6);
    }
  }
}

// ---------------------------------------------------------------- bad input

TEST(HfvcShelf, SetTaskAndSynthesizeRejectBadInput) {
  const Case good = tip_case(0.01);
  HfvcSynthesizer synthesizer;
  HfvcCommand command;
  HfvcStepReport report;
  auto expect_error = [](const logs::Status& s, const std::string& text) {
    EXPECT_FALSE(s.is_ok()) << text;
    EXPECT_NE(s.message().find(text), std::string::npos) << s.message();
  };
  expect_error(synthesizer.synthesize(good.X_WO, command, report), "before set_task");
  auto bad_task = [&](auto edit, const std::string& text) {
    HfvcTask task = good.task;
    edit(task);
    expect_error(synthesizer.set_task(task), text);
    // A rejected task leaves none.
    expect_error(synthesizer.synthesize(good.X_WO, command, report), "before set_task");
  };
  bad_task([](HfvcTask& t) { t.mass = 0; }, "mass must be positive");
  bad_task([](HfvcTask& t) { t.mass = -1; }, "mass must be positive");
  bad_task([](HfvcTask& t) { t.mass = kNaN; }, "mass must be positive");
  bad_task([](HfvcTask& t) { t.object.dimensions.z() = 0; }, "dimensions must be positive");
  bad_task([](HfvcTask& t) { t.contacts[0].p_W.x() = kNaN; }, "environment contact is not finite");
  bad_task([](HfvcTask& t) { t.contacts[0].mu = kNaN; }, "environment contact is not finite");
  bad_task([](HfvcTask& t) { t.n_OH = Vector3d(0, 2, 0); }, "n_OH must be a unit vector");
  bad_task([](HfvcTask& t) { t.p_OH.y() = kNaN; }, "contact point and normal must be finite");
  bad_task([](HfvcTask& t) { t.contacts[0].n_W *= 2; }, "not a unit vector");
  bad_task([](HfvcTask& t) { t.contacts[0].mu = INFINITY; }, "environment contact is not finite");
  bad_task([](HfvcTask& t) { t.X_WG.translation().z() = kNaN; }, "non-finite subgoal pose");
  bad_task([](HfvcTask& t) { t.hand_patch_half_size = -0.01; }, "hand_patch_half_size");
  ASSERT_TRUE(synthesizer.set_task(good.task).is_ok());
  Isometry3d bad = good.X_WO;
  bad.linear()(0, 0) = kNaN;
  expect_error(synthesizer.synthesize(bad, command, report), "non-finite object pose");
  EXPECT_TRUE(synthesizer.synthesize(good.X_WO, command, report).is_ok());
}

// A sliding contact's p_O feeds contact_position() and so the velocity step's constraint rows;
// a non-finite one must be refused up front (synthesize() would otherwise run Eigen's JacobiSVD on
// NaN, whose rank() then reads an empty vector: a segmentation fault, seen with Eigen 3.4).
TEST(HfvcShelf, SetTaskRejectsANonFiniteContactPointOnTheObject) {
  HfvcTask task = push_case(0.0).task;
  ASSERT_EQ(task.contacts[0].mode, ContactMode::kSliding);
  task.contacts[0].p_O.x() = kNaN;
  HfvcSynthesizer synthesizer;
  const logs::Status s = synthesizer.set_task(task);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("environment contact is not finite"), std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace pivot
