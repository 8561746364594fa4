// The two published HFVC cases of shared/reference/FACTS.md as generic problems, for the tests
// and the synthesis benchmark.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "pivot/hfvc.hpp"

namespace pivot::test_cases {

using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

inline Eigen::Matrix3d skew(const Vector3d& p) {
  Eigen::Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

// Case 1: flipping a box against a corner (2D); v = [y_o, z_o, θ, y_h, z_h].
inline HfvcProblem flip_against_corner() {
  HfvcProblem p;
  p.N_all.resize(6, 5);
  p.N_all << -1, 0, 0, 1, 0,  // hand normal
      0, -1, -0.05, 0, 1,     // hand tangent
      0, 1, -0.05, 0, 0,      // table normal
      1, 0, -0.01, 0, 0,      // wall normal
      1, 0, 0.01, 0, 0,       // table tangent (sliding)
      0, 1, -0.05, 0, 0;      // wall tangent (sliding)
  p.n_velocity_rows = 4;
  p.n_actuated = 2;
  p.G = MatrixXd::Zero(1, 5);
  p.G(0, 1) = 1;
  p.b_G = VectorXd::Constant(1, 0.05);
  p.F = VectorXd::Zero(5);
  p.F(1) = -0.12 * 9.8;
  // Guards: hand friction 0.7, hand normal ≥ 5 N, −5 ≤ λ3, λ4 ≤ 100.
  p.A = MatrixXd::Zero(7, 6);
  p.b_A = VectorXd::Zero(7);
  p.A.row(0) << -0.7, 1, 0, 0, 0, 0;
  p.A.row(1) << -0.7, -1, 0, 0, 0, 0;
  p.A(2, 0) = -1, p.b_A(2) = -5;
  p.A(3, 2) = -1, p.b_A(3) = 5;
  p.A(4, 2) = 1, p.b_A(4) = 100;
  p.A(5, 3) = -1, p.b_A(5) = 5;
  p.A(6, 3) = 1, p.b_A(6) = 100;
  // Sliding friction 0.4: λ5 + 0.4 λ3 = 0, 0.4 λ4 − λ6 = 0.
  p.A_eq = MatrixXd::Zero(2, 6);
  p.A_eq.row(0) << 0, 0, 0.4, 0, 1, 0;
  p.A_eq.row(1) << 0, 0, 0, 0.4, 0, -1;
  p.b_eq = VectorXd::Zero(2);
  return p;
}

// Six-sided friction pyramid on a 3-D contact force starting at column c (normal along z).
inline void add_pyramid(MatrixXd& A, VectorXd& b, int& row, int c, double mu) {
  for (int k = 0; k < 6; ++k) {
    const double theta = k * M_PI / 3.0;
    A(row, c + 0) = std::cos(theta);
    A(row, c + 1) = std::sin(theta);
    A(row, c + 2) = -mu * std::cos(M_PI / 6.0);
    b(row) = 0;
    ++row;
  }
}

// Case 2: tilting a block about a table edge (3D); v = [object body linear, angular, hand linear].
inline HfvcProblem tilt_about_edge() {
  HfvcProblem p;
  p.N_all = MatrixXd::Zero(9, 9);
  const Vector3d p_OH(-0.0075, 0, 0.075);
  p.N_all.block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
  p.N_all.block<3, 3>(0, 3) = skew(p_OH);
  p.N_all.block<3, 3>(0, 6) = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 2; ++i) {
    const Vector3d p_T(0, i == 0 ? 0.0375 : -0.0375, 0);
    p.N_all.block<3, 3>(3 + 3 * i, 0) = Eigen::Matrix3d::Identity();
    p.N_all.block<3, 3>(3 + 3 * i, 3) = -skew(p_T);
  }
  p.n_velocity_rows = 9;
  p.n_actuated = 3;
  p.G = MatrixXd::Zero(6, 9);
  p.G.leftCols(6).setIdentity();
  p.b_G = VectorXd::Zero(6);
  p.b_G(4) = 0.5;
  p.F = VectorXd::Zero(9);
  p.F(2) = -4.9;
  p.F(8) = -2.94;
  p.A = MatrixXd::Zero(19, 9);
  p.b_A = VectorXd::Zero(19);
  int row = 0;
  for (int c = 0; c < 9; c += 3) add_pyramid(p.A, p.b_A, row, c, 0.8);
  p.A(row, 2) = -1, p.b_A(row) = -10;  // hand normal ≥ 10 N
  return p;
}

}  // namespace pivot::test_cases
