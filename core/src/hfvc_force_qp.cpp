// The force QP of HFVC synthesis step 3 (hfvc_force_qp.hpp).
#include "hfvc_force_qp.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace pivot::internal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d skew(const Vector3d& p) {
  Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

// Orthonormal tangents of the plane with unit normal n (columns).
Eigen::Matrix<double, 3, 2> tangents(const Vector3d& n) {
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(n);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(3, 3);
  return Q.rightCols(2);
}

// P rows of the pyramid inscribed in the cone of `mu` about n, on the force at `column`.
void add_pyramid(QpProblem& qp, int& row, int column, const Vector3d& n, double mu, int P) {
  const Eigen::Matrix<double, 3, 2> T = tangents(n);
  for (int j = 0; j < P; ++j) {
    const double a = 2 * M_PI * j / P;
    const Vector3d d = T.col(0) * std::cos(a) + T.col(1) * std::sin(a);
    qp.C.block(row, column, 1, 3) = (d - mu * std::cos(M_PI / P) * n).transpose();
    qp.c_upper(row++) = 0.0;
  }
}

}  // namespace

ForceQpLayout build_force_qp(const ForceQpInput& in, QpProblem& qp) {
  const int P = in.pyramid_sides;
  ForceQpLayout L;
  L.environment = static_cast<int>(in.environment.size());
  L.hand_points = static_cast<int>(in.hand_r_W.size());
  L.generators = static_cast<int>(in.generators.size());
  L.hand_column = 3 * L.environment;
  L.generator_column = L.hand_column + 3 * L.hand_points;
  L.slack_column = L.generator_column + L.generators;
  L.variables = L.slack_column + 6;
  int rows = 6;
  for (const ForceQpContact& c : in.environment) rows += c.sliding ? 3 : P;
  L.hand_pyramid_row = rows;
  rows += P * L.hand_points;
  L.hand_normal_row = rows;
  L.rows = rows + 1;

  qp.resize(L.variables, L.rows);
  qp.H.diagonal().head(L.generator_column).setConstant(2.0);
  qp.H.diagonal().segment(L.generator_column, L.generators).setConstant(2e-3);
  qp.H.diagonal().tail(6).setConstant(2.0 * kForceQpSlackWeight);

  // Balance: forces and torques about the centre, minus the mass times the acceleration.
  qp.C.block(0, L.slack_column, 6, 6).setIdentity();
  for (int i = 0; i < L.environment; ++i) {
    const ForceQpContact& c = in.environment[i];
    qp.C.block(0, 3 * i, 3, 3).setIdentity();
    qp.C.block(3, 3 * i, 3, 3) = skew(c.r_W);
    qp.g.segment<3>(3 * i) = -2.0 * in.desired_normal_force * c.n_W;
  }
  for (int j = 0; j < L.hand_points; ++j) {
    qp.C.block(0, L.hand_column + 3 * j, 3, 3).setIdentity();
    qp.C.block(3, L.hand_column + 3 * j, 3, 3) = skew(in.hand_r_W[j]);
  }
  for (int k = 0; k < L.generators; ++k) {
    qp.C.block(0, L.generator_column + k, 3, 1) = -in.mass * in.generators[k].head<3>();
    qp.C.block(3, L.generator_column + k, 3, 1) = -in.inertia_W * in.generators[k].tail<3>();
  }
  qp.c_lower.head<3>() = Vector3d(0, 0, in.mass * in.gravity);
  qp.c_upper.head<3>() = qp.c_lower.head<3>();
  qp.c_lower.segment<3>(3).setZero();
  qp.c_upper.segment<3>(3).setZero();

  // Friction at the environment: pyramids at sticking contacts, the cone's edge at sliding ones.
  int row = 6;
  for (int i = 0; i < L.environment; ++i) {
    const ForceQpContact& c = in.environment[i];
    if (!c.sliding) {
      add_pyramid(qp, row, 3 * i, c.n_W, c.mu, P);
      continue;
    }
    const Eigen::Matrix<double, 3, 2> T = tangents(c.n_W);
    for (int j = 0; j < 2; ++j) {
      qp.C.block(row, 3 * i, 1, 3) = (T.col(j) + c.mu * T.col(j).dot(c.slip_W) * c.n_W).transpose();
      qp.c_lower(row) = 0.0;
      qp.c_upper(row++) = 0.0;
    }
    qp.C.block(row, 3 * i, 1, 3) = c.n_W.transpose();
    qp.c_lower(row++) = 0.0;
  }
  // The hand: a pyramid per point, then one row for the floor of the total normal force.
  for (int j = 0; j < L.hand_points; ++j)
    add_pyramid(qp, row, L.hand_column + 3 * j, in.hand_n_W, in.hand_friction, P);
  for (int j = 0; j < L.hand_points; ++j)
    qp.C.block(L.hand_normal_row, L.hand_column + 3 * j, 1, 3) = in.hand_n_W.transpose();
  qp.c_lower(L.hand_normal_row) = in.min_hand_normal_force;

  qp.x_lower.segment(L.generator_column, L.generators).setZero();
  qp.x_upper.segment(L.generator_column, L.generators).setConstant(in.max_acceleration);
  qp.C = qp.C.unaryExpr([](double v) { return std::abs(v) < 1e-14 ? 0.0 : v; });
  return L;
}

}  // namespace pivot::internal
