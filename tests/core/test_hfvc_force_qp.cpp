// The force QP of HFVC synthesis step 3, its matrices held against ones assembled by hand for a
// box on the floor, sliding along a wall, pushed by a four-corner patch.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "hfvc_force_qp.hpp"

namespace pivot::internal {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;

Matrix3d cross_matrix(const Vector3d& p) {
  Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

// A sticking floor contact, a sliding wall contact, a patch of four corners on the front face
// (normal +y into the object), two acceleration generators.
ForceQpInput patch_input() {
  ForceQpInput in;
  ForceQpContact floor;
  floor.r_W = Vector3d(-0.03, -0.025, -0.02);
  floor.n_W = Vector3d::UnitZ();
  floor.mu = 0.5;
  ForceQpContact wall;
  wall.r_W = Vector3d(-0.03, 0.025, -0.02);
  wall.n_W = Vector3d::UnitX();
  wall.mu = 0.1;
  wall.sliding = true;
  wall.slip_W = Vector3d::UnitY();
  in.environment = {floor, wall};
  for (double a : {-0.01, 0.01})
    for (double b : {-0.01, 0.01}) in.hand_r_W.push_back(Vector3d(a, -0.025, -0.01 + b));
  in.hand_n_W = Vector3d::UnitY();
  Vector6d g1, g2;
  g1 << 0, 1, 0, 0, 0, 0;
  g2 << 0, 0.9, 0, 0, 0, 0.3;
  in.generators = {g1, g2};
  in.mass = 0.2;
  in.inertia_W = Vector3d(1e-4, 2e-4, 3e-4).asDiagonal();
  in.pyramid_sides = 8;
  in.hand_friction = 0.8;
  in.min_hand_normal_force = 0.6;
  return in;
}

TEST(ForceQp, LayoutCountsEveryBlock) {
  QpProblem qp;
  const ForceQpLayout L = build_force_qp(patch_input(), qp);
  EXPECT_EQ(L.environment, 2);
  EXPECT_EQ(L.hand_points, 4);
  EXPECT_EQ(L.generators, 2);
  EXPECT_EQ(L.hand_column, 6);
  EXPECT_EQ(L.generator_column, 18);
  EXPECT_EQ(L.slack_column, 20);
  EXPECT_EQ(L.variables, 26);
  // 6 balance, 8 floor pyramid, 3 wall sliding, 4 × 8 hand pyramids, 1 normal floor.
  EXPECT_EQ(L.hand_pyramid_row, 17);
  EXPECT_EQ(L.hand_normal_row, 49);
  EXPECT_EQ(L.rows, 50);
  EXPECT_EQ(qp.C.rows(), 50);
  EXPECT_EQ(qp.C.cols(), 26);
}

// The balance rows, the hand's normal-force row and the bounds, entry by entry.
TEST(ForceQp, BalanceAndHandNormalRowsMatchAHandAssembledMatrix) {
  const ForceQpInput in = patch_input();
  QpProblem qp;
  const ForceQpLayout L = build_force_qp(in, qp);
  MatrixXd E = MatrixXd::Zero(7, 26);
  // Forces: every contact force and the generators' inertial terms; torques about the centre.
  for (int c = 0; c < 6; ++c) {
    const Vector3d r = c < 2 ? in.environment[c].r_W : in.hand_r_W[c - 2];
    E.block(0, 3 * c, 3, 3) = Matrix3d::Identity();
    E.block(3, 3 * c, 3, 3) = cross_matrix(r);
  }
  for (int k = 0; k < 2; ++k) {
    E.block(0, 18 + k, 3, 1) = -0.2 * in.generators[k].head<3>();
    E.block(3, 18 + k, 3, 1) = -in.inertia_W * in.generators[k].tail<3>();
  }
  E.block(0, 20, 6, 6) = Eigen::Matrix<double, 6, 6>::Identity();
  // The normal row: n_h (here +y) on each of the four corners' forces, nothing else.
  for (int j = 0; j < 4; ++j) E(6, 6 + 3 * j + 1) = 1.0;
  EXPECT_LT((qp.C.topRows(6) - E.topRows(6)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((qp.C.row(L.hand_normal_row) - E.row(6)).cwiseAbs().maxCoeff(), 1e-14)
      << qp.C.row(L.hand_normal_row);
  EXPECT_DOUBLE_EQ(qp.c_lower(L.hand_normal_row), 0.6);
  EXPECT_GE(qp.c_upper(L.hand_normal_row), 1e19);
  // Balance: gravity on the forces, zero torque.
  EXPECT_LT((qp.c_lower.head<3>() - Vector3d(0, 0, 0.2 * 9.81)).norm(), 1e-12);
  EXPECT_LT((qp.c_upper.head<6>() - qp.c_lower.head<6>()).norm(), 1e-15);
  // Generators bounded in [0, max], the rest free.
  EXPECT_EQ(qp.x_lower(18), 0.0);
  EXPECT_EQ(qp.x_upper(19), 2.0);
  EXPECT_LE(qp.x_lower(0), -1e19);
}

// Each pyramid row touches only its own contact's force, as (d_j − μ cos(π/P) n) with d_j unit
// tangents P evenly spaced directions apart; sliding rows put the force on the cone's edge.
TEST(ForceQp, FrictionRowsTouchOnlyTheirOwnContact) {
  const ForceQpInput in = patch_input();
  QpProblem qp;
  const ForceQpLayout L = build_force_qp(in, qp);
  const double inscribed = std::cos(M_PI / 8);
  auto check_pyramid = [&](int first_row, int column, const Vector3d& n, double mu) {
    Vector3d d0 = Vector3d::Zero();
    for (int j = 0; j < 8; ++j) {
      const int row = first_row + j;
      SCOPED_TRACE(row);
      MatrixXd others = qp.C.row(row);
      others.block(0, column, 1, 3).setZero();
      EXPECT_EQ(others.cwiseAbs().maxCoeff(), 0.0);
      const Vector3d a = qp.C.block(row, column, 1, 3).transpose();
      EXPECT_NEAR(a.dot(n), -mu * inscribed, 1e-12);
      const Vector3d d = a - a.dot(n) * n;
      EXPECT_NEAR(d.norm(), 1.0, 1e-12);
      if (j == 0) d0 = d;
      EXPECT_NEAR(d.dot(d0), std::cos(2 * M_PI * j / 8), 1e-12);
      EXPECT_LE(qp.c_lower(row), -1e19);
      EXPECT_EQ(qp.c_upper(row), 0.0);
    }
  };
  check_pyramid(6, 0, Vector3d::UnitZ(), 0.5);
  for (int j = 0; j < 4; ++j)
    check_pyramid(L.hand_pyramid_row + 8 * j, 6 + 3 * j, in.hand_n_W, 0.8);
  // The sliding wall contact: the tangential force is −μ (normal force) along the slip.
  const Eigen::Matrix<double, 2, 3> S = qp.C.block(14, 3, 2, 3);
  const Vector3d lambda = Vector3d(2.0, -0.2, 0.0);  // 2 N normal, 0.2 N against +y
  EXPECT_LT((S * lambda).norm(), 1e-12);
  EXPECT_GT((S * Vector3d(2.0, 0.2, 0.0)).norm(), 0.1);  // along the slip is not allowed
  EXPECT_LT((S * Vector3d(2.0, -0.2, 0.1)).norm(), 1.0);
  EXPECT_GT((S * Vector3d(2.0, -0.2, 0.1)).norm(), 0.05);  // nor off the slip's line
  EXPECT_LT((qp.C.block(16, 3, 1, 3) - Vector3d::UnitX().transpose()).norm(), 1e-15);
  EXPECT_EQ(qp.c_lower(16), 0.0);
}

// The floor on the hand's normal force counts the patch's whole normal force: four corners each
// pressing 0.15 N meet a 0.6 N floor, three of them do not.
TEST(ForceQp, TheHandsNormalFloorCountsEveryCorner) {
  QpProblem qp;
  const ForceQpLayout L = build_force_qp(patch_input(), qp);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(L.variables);
  for (int j = 0; j < 4; ++j) x(L.hand_column + 3 * j + 1) = 0.15;
  EXPECT_NEAR(qp.C.row(L.hand_normal_row).dot(x), 0.6, 1e-15);
  x(L.hand_column + 1) = 0.0;
  EXPECT_NEAR(qp.C.row(L.hand_normal_row).dot(x), 0.45, 1e-15);
}

}  // namespace
}  // namespace pivot::internal
