// Contact manifolds against hand-computed geometry, and the engine's per-contact cone solve
// against its optimality conditions and a brute-force search.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "../../sim/src/physics_internal.hpp"
#include "pivot/sim/contact.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim {
namespace {

Shape box_shape(const Eigen::Vector3d& size) {
  Shape s;
  s.hull = make_box_hull(size);
  return s;
}

Eigen::Isometry3d at(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

const Shape& floor_shape() {
  static const Shape s = box_shape({2, 2, 0.1});
  return s;
}
const Eigen::Isometry3d kFloor = at(0, 0, -0.05);  // top face z = 0

TEST(ConvexHull, BoxAndCylinderHullsAreClosedAndOutward) {
  for (const ConvexHull& h : {make_box_hull({0.1, 0.2, 0.3}), make_cylinder_hull(0.05, 0.1, 16)}) {
    // Every vertex lies on or behind every face plane, and each face's loop lies on its plane.
    for (const auto& f : h.faces) {
      for (const auto& v : h.vertices) EXPECT_LE(f.normal.dot(v) - f.offset, 1e-12);
      for (int i : f.loop) EXPECT_NEAR(f.normal.dot(h.vertices[i]), f.offset, 1e-12);
    }
    // Euler's formula V - E + F = 2.
    EXPECT_EQ(static_cast<int>(h.vertices.size() - h.edges.size() + h.faces.size()), 2);
  }
  EXPECT_EQ(make_box_hull({1, 1, 1}).edge_directions.size(), 3u);
}

TEST(ConvexHull, MeshHullMergesCoplanarTrianglesAndRejectsConcaveMeshes) {
  ConvexHull h;
  ASSERT_TRUE(make_hull_from_mesh(make_box_mesh({0.1, 0.2, 0.3}), h).is_ok());
  EXPECT_EQ(h.vertices.size(), 8u);
  EXPECT_EQ(h.faces.size(), 6u);
  TriangleMesh dented = make_box_mesh({0.1, 0.1, 0.1});
  dented.vertices.push_back({0, 0, 0.02});  // a vertex pushed inwards, fanned into the top face
  const int top = static_cast<int>(dented.vertices.size()) - 1;
  std::vector<Eigen::Vector3i> tris;
  for (const auto& t : dented.triangles) {
    bool on_top = true;
    for (int k = 0; k < 3; ++k) on_top = on_top && dented.vertices[t[k]].z() > 0.049;
    if (!on_top) tris.push_back(t);
  }
  // Fan the four top corners around the dent.
  std::vector<int> corners;
  for (int i = 0; i < top; ++i)
    if (dented.vertices[i].z() > 0.049) corners.push_back(i);
  std::sort(corners.begin(), corners.end(), [&](int a, int b) {
    return std::atan2(dented.vertices[a].y(), dented.vertices[a].x()) <
           std::atan2(dented.vertices[b].y(), dented.vertices[b].x());
  });
  for (std::size_t k = 0; k < corners.size(); ++k)
    tris.emplace_back(corners[k], corners[(k + 1) % corners.size()], top);
  dented.triangles = tris;
  const Status s = make_hull_from_mesh(dented, h);
  ASSERT_FALSE(s.is_ok());
  EXPECT_EQ(s.message().substr(0, 26), "mesh is not convex: vertex");
}

TEST(Contact, BoxLyingOnTheFloorHasFourPoints) {
  std::vector<ContactPoint> out;
  const Eigen::Vector3d size(0.1, 0.08, 0.05);
  ASSERT_EQ(collide(floor_shape(), kFloor, box_shape(size), at(0.1, 0.2, 0.025 - 1e-4), 1e-3, out),
            4);
  for (const auto& c : out) {
    EXPECT_NEAR(c.gap, -1e-4, 1e-12);
    EXPECT_NEAR(c.n_W.z(), 1.0, 1e-12);  // from the floor towards the box
    EXPECT_NEAR(std::abs(c.p_W.x() - 0.1), 0.05, 1e-12);
    EXPECT_NEAR(std::abs(c.p_W.y() - 0.2), 0.04, 1e-12);
  }
  out.clear();
  EXPECT_EQ(collide(floor_shape(), kFloor, box_shape(size), at(0, 0, 0.03), 1e-3, out), 0);
}

TEST(Contact, BoxOnItsEdgeHasTwoPoints) {
  std::vector<ContactPoint> out;
  const double a = 0.1, angle = 0.5;  // a cube tilted about x, resting on one edge
  const double z = a / 2 * (std::cos(angle) + std::sin(angle));
  const Eigen::Isometry3d X =
      at(0, 0, z - 2e-4) * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX());
  ASSERT_EQ(collide(floor_shape(), kFloor, box_shape({a, a, a}), X, 1e-3, out), 2);
  for (const auto& c : out) {
    EXPECT_NEAR(c.gap, -2e-4, 1e-9);
    EXPECT_NEAR(std::abs(c.p_W.x()), a / 2, 1e-9);
  }
  EXPECT_NEAR(out[0].p_W.y(), out[1].p_W.y(), 1e-9);
}

TEST(Contact, CylinderOnItsSideTouchesAlongALineAndStandingOnItsCap) {
  Shape can;
  can.hull = make_cylinder_hull(0.03, 0.1, 32);
  std::vector<ContactPoint> out;
  // Lying along x with a vertex line at the bottom: rotate z to x, then put the vertex down.
  const Eigen::Isometry3d lying =
      at(0, 0, 0.03 - 1e-4) * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitZ());
  // (A margin below the next vertex line's height, r (1 - cos 11.25°) = 0.58 mm.)
  const int n = collide(floor_shape(), kFloor, can, lying, 2e-4, out);
  ASSERT_GE(n, 2);
  double lo = 1, hi = -1;
  for (const auto& c : out) {
    EXPECT_NEAR(c.p_W.y(), 0.0, 1e-9);
    lo = std::min(lo, c.p_W.x()), hi = std::max(hi, c.p_W.x());
  }
  EXPECT_NEAR(hi - lo, 0.1, 1e-9);  // the contact line spans the can's length
  out.clear();
  ASSERT_EQ(collide(floor_shape(), kFloor, can, at(0, 0, 0.05 - 1e-4), 1e-3, out), 4);
  for (const auto& c : out) EXPECT_NEAR(std::hypot(c.p_W.x(), c.p_W.y()), 0.03, 1e-9);
}

TEST(Contact, SphereAgainstBoxFaceEdgeAndCorner) {
  Shape ball;
  ball.type = ShapeType::kSphere;
  ball.radius = 0.005;
  const Shape box = box_shape({0.1, 0.1, 0.1});
  std::vector<ContactPoint> out;
  // Face: sphere 1 mm from the +x face; the normal points from the sphere (A) into the box (B).
  ASSERT_EQ(collide(ball, at(0.056, 0.01, 0.0), box, at(0, 0, 0), 2e-3, out), 1);
  EXPECT_NEAR(out[0].gap, 0.001, 1e-12);
  EXPECT_NEAR(out[0].n_W.x(), -1.0, 1e-12);
  // Corner: along the diagonal.
  out.clear();
  const double d = 0.05 + 0.006 / std::sqrt(3.0);
  ASSERT_EQ(collide(box, at(0, 0, 0), ball, at(d, d, d), 2e-3, out), 1);
  EXPECT_NEAR(out[0].gap, 0.001, 1e-12);
  EXPECT_NEAR(out[0].n_W.x(), 1.0 / std::sqrt(3.0), 1e-12);
  // Inside: the shallowest face wins.
  out.clear();
  ASSERT_EQ(collide(box, at(0, 0, 0), ball, at(0, 0, 0.048), 2e-3, out), 1);
  EXPECT_NEAR(out[0].gap, -0.007, 1e-12);
  EXPECT_NEAR(out[0].n_W.z(), 1.0, 1e-12);
}

TEST(Contact, CrossedEdgesGiveOnePointAtTheirClosestApproach) {
  const Shape bar = box_shape({0.2, 0.02, 0.02});
  std::vector<ContactPoint> out;
  // A bar along x rotated 45° about x (an edge on top), and a bar along y rotated 45° about y
  // (an edge at the bottom) just above it.
  const double e = 0.01 * std::sqrt(2.0);
  const Eigen::Isometry3d lower =
      Eigen::Isometry3d(Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitX()));
  const Eigen::Isometry3d upper =
      at(0, 0, 2 * e + 5e-4) * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
      Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitX());
  ASSERT_EQ(collide(bar, lower, bar, upper, 1e-3, out), 1);
  EXPECT_NEAR(out[0].gap, 5e-4, 1e-9);
  EXPECT_NEAR(out[0].n_W.z(), 1.0, 1e-9);
  EXPECT_NEAR(out[0].p_W.norm(), e + 2.5e-4, 1e-9);
}

// --- the cone block solve --------------------------------------------------------------------

double objective(const Eigen::Matrix3d& W, const Eigen::Vector3d& c, const Eigen::Vector3d& l) {
  return 0.5 * l.dot(W * l) + c.dot(l);
}

TEST(ContactBlock, SolutionIsFeasibleAndBeatsEveryConePointOnAGrid) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Matrix3d A;
    for (int i = 0; i < 9; ++i) A(i / 3, i % 3) = u(rng);
    const Eigen::Matrix3d W = A * A.transpose() + 0.05 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d c(u(rng), u(rng), u(rng));
    const double mu = 0.1 + 0.9 * (u(rng) + 1) / 2;
    const Eigen::Vector3d l = internal::solve_contact_block(W, c, mu);
    ASSERT_GE(l.x(), 0.0);
    ASSERT_LE(std::hypot(l.y(), l.z()), mu * l.x() * (1 + 1e-9) + 1e-15);
    const double f = objective(W, c, l);
    // Brute force over the cone: normal magnitudes × friction radii × angles.
    double best = 0.0;
    for (double s = 0; s <= 8; s += 0.05)
      for (double r = 0; r <= 1.0; r += 0.1)
        for (int k = 0; k < 72; ++k) {
          const double t = 2 * std::numbers::pi * k / 72;
          const Eigen::Vector3d q(s, mu * r * s * std::cos(t), mu * r * s * std::sin(t));
          best = std::min(best, objective(W, c, q));
        }
    EXPECT_LE(f, best + 1e-12) << "trial " << trial;
    // Optimality: the objective's gradient g = Wl + c is in the dual cone and orthogonal to l.
    const Eigen::Vector3d g = W * l + c;
    EXPECT_NEAR(g.dot(l), 0.0, 1e-8) << "trial " << trial;
    EXPECT_GE(g.x() * mu + 1e-8, std::hypot(g.y(), g.z()) * mu * mu) << "trial " << trial;
  }
}

// Friction is the same in every direction: a box pushed by a constant horizontal force just
// below/above μmg stays/slides whatever the direction.
TEST(ContactBlock, FrictionIsIsotropic) {
  for (int k = 0; k < 8; ++k) {
    const double angle = k * std::numbers::pi / 8;
    for (const double ratio : {0.97, 1.03}) {
      PhysicsOptions o;
      o.inertia = true;
      PhysicsModel m(o);
      int ground, box;
      ASSERT_TRUE(
          m.add_static_box("ground", kFloor, {2, 2, 0.1}, Material::kShelfBottom, &ground).is_ok());
      ASSERT_TRUE(m.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &box).is_ok());
      PhysicsData d(m);
      const double F = ratio * 0.5 * 0.5 * 9.81;
      d.external_wrench_W[box].head<2>() = F * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(m, d).is_ok());
      const double moved = d.X_WB[box].translation().head<2>().norm();
      if (ratio < 1) {
        EXPECT_LT(moved, 1e-5) << "angle " << angle;
      } else {
        const double a = (F - 0.5 * 0.5 * 9.81) / 0.5;
        EXPECT_NEAR(moved, 0.5 * a, 0.1 * 0.5 * a) << "angle " << angle;
      }
    }
  }
}

}  // namespace
}  // namespace pivot::sim
