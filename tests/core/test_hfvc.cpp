// The generic HFVC form against the two published cases (shared/reference/FACTS.md): the split,
// the world-frame hand velocity and force to 1e-3, and force magnitudes that satisfy every guard
// and the balance, checked through the KKT residual and constraint violations.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "core/hfvc_cases.hpp"
#include "pivot/hfvc.hpp"

namespace pivot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test_cases::add_pyramid;
using test_cases::flip_against_corner;
using test_cases::tilt_about_edge;

int lu_rank(const MatrixXd& M) {
  Eigen::FullPivLU<MatrixXd> lu(M);
  lu.setThreshold(1e-9);
  return static_cast<int>(lu.rank());
}

// n_av = rank([N; G]) − rank(N), by an LU rather than the solver's SVD.
int expected_n_av(const HfvcProblem& p) {
  const MatrixXd N = p.N_all.topRows(p.n_velocity_rows);
  MatrixXd NG(N.rows() + p.G.rows(), N.cols());
  NG << N, p.G;
  return lu_rank(NG) - lu_rank(N);
}

// Every guard and the balance, evaluated from the returned numbers alone.
void expect_feasible(const HfvcProblem& p, const HfvcSolution& s) {
  const int n_a = p.n_actuated;
  VectorXd f = VectorXd::Zero(p.N_all.cols());
  f.tail(n_a) = s.T.transpose() * (VectorXd(n_a) << s.eta_reaction, s.eta_f).finished();
  EXPECT_LT((p.N_all.transpose() * s.lambda + f + p.F).cwiseAbs().maxCoeff(), 1e-7);
  if (p.A.rows() > 0) {
    EXPECT_LT((p.A * s.lambda - p.b_A).maxCoeff(), 1e-7);
  }
  if (p.A_eq.rows() > 0) {
    EXPECT_LT((p.A_eq * s.lambda - p.b_eq).cwiseAbs().maxCoeff(), 1e-7);
  }
  EXPECT_LT(s.kkt_stationarity, 1e-6);
  EXPECT_LT(s.max_violation, 1e-7);
  // T is orthonormal.
  EXPECT_LT((s.T * s.T.transpose() - MatrixXd::Identity(n_a, n_a)).norm(), 1e-9);
}

TEST(Hfvc, FlipAgainstCornerMatchesThePublishedCase) {
  const HfvcProblem p = flip_against_corner();
  HfvcSolution s;
  const logs::Status status = solve_hfvc(p, s);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(s.n_av, 1);
  EXPECT_EQ(s.n_af, 1);
  EXPECT_EQ(s.n_av, expected_n_av(p));
  EXPECT_NEAR(s.velocity_actuated(0), 0.01, 1e-3);
  EXPECT_NEAR(s.velocity_actuated(1), 0.1, 1e-3);
  // The velocity direction, up to the sign of the basis row.
  EXPECT_NEAR(std::abs(s.T(0, 0)), 0.0995, 1e-3);
  EXPECT_NEAR(std::abs(s.T(0, 1)), 0.9950, 1e-3);
  EXPECT_NEAR(std::abs(s.T(1, 0)), 0.9950, 1e-3);
  EXPECT_NEAR(std::abs(s.eta_f(0)), 5.07, 5e-3);
  EXPECT_NEAR(s.force_actuated(0), -5.046, 1e-3);
  EXPECT_NEAR(s.force_actuated(1), 0.505, 1e-3);
  // The hand's normal-force guard is what binds.
  EXPECT_NEAR(s.lambda(0), 5.0, 1e-5);
  expect_feasible(p, s);
}

TEST(Hfvc, TiltAboutTableEdgeMatchesThePublishedCase) {
  const HfvcProblem p = tilt_about_edge();
  HfvcSolution s;
  const logs::Status status = solve_hfvc(p, s);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(s.n_av, 1);
  EXPECT_EQ(s.n_af, 2);
  EXPECT_EQ(s.n_av, expected_n_av(p));
  EXPECT_NEAR(s.velocity_actuated(0), 0.0375, 1e-3);
  EXPECT_NEAR(s.velocity_actuated(1), 0.0, 1e-3);
  EXPECT_NEAR(s.velocity_actuated(2), 0.00375, 1e-3);
  EXPECT_NEAR(std::abs(s.T(0, 0)), 0.9950, 1e-3);
  EXPECT_NEAR(std::abs(s.T(0, 2)), 0.0995, 1e-3);
  EXPECT_NEAR(s.force_actuated(0), 0.709, 1e-3);
  EXPECT_NEAR(s.force_actuated(1), 0.0, 1e-3);
  EXPECT_NEAR(s.force_actuated(2), -7.089, 1e-3);
  // Contact forces: hand ≈ (−1, 0, 10), each table point ≈ (−0.5, 0, 7.45).
  EXPECT_NEAR(s.lambda(0), -1.0, 1e-3);
  EXPECT_NEAR(s.lambda(2), 10.0, 1e-3);
  for (int i : {3, 6}) {
    EXPECT_NEAR(s.lambda(i), -0.5, 1e-3);
    EXPECT_NEAR(s.lambda(i + 1), 0.0, 1e-3);
    EXPECT_NEAR(s.lambda(i + 2), 7.45, 1e-3);
  }
  expect_feasible(p, s);
}

TEST(Hfvc, TheSolverGivesTheSameAnswerWhenReused) {
  // Warm-started re-solves (ReOptimizeTNLP) agree with a cold solve.
  HfvcSolver solver;
  const HfvcProblem p = tilt_about_edge();
  HfvcSolution cold, warm;
  ASSERT_TRUE(solver.solve(p, cold).is_ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(solver.solve(p, warm).is_ok());
  EXPECT_LT((warm.lambda - cold.lambda).norm(), 1e-6);
  EXPECT_LT((warm.force_actuated - cold.force_actuated).norm(), 1e-6);
  // Another problem on the same solver, then back.
  HfvcSolution other;
  ASSERT_TRUE(solver.solve(flip_against_corner(), other).is_ok());
  ASSERT_TRUE(solver.solve(p, warm).is_ok());
  EXPECT_LT((warm.lambda - cold.lambda).norm(), 1e-6);
}

TEST(Hfvc, InfeasibleGuardsAreReported) {
  HfvcProblem p = tilt_about_edge();
  // Friction 0.01 cannot hold the tilting block: the force QP has no solution.
  p.A.setZero();
  p.b_A.setZero();
  int row = 0;
  for (int c = 0; c < 9; c += 3) add_pyramid(p.A, p.b_A, row, c, 0.01);
  p.A(row, 2) = -1, p.b_A(row) = -10;
  HfvcSolution s;
  const logs::Status status = solve_hfvc(p, s);
  ASSERT_FALSE(status.is_ok());
  EXPECT_NE(status.message().find("force QP"), std::string::npos) << status.message();
}

TEST(Hfvc, BadProblemsAreRefusedWithAReason) {
  HfvcSolution s;
  HfvcProblem p = flip_against_corner();
  p.F.resize(3);
  EXPECT_NE(solve_hfvc(p, s).message().find("F has 3 entries"), std::string::npos);
  p = flip_against_corner();
  p.n_actuated = 7;
  EXPECT_NE(solve_hfvc(p, s).message().find("n_actuated 7"), std::string::npos);
  p = flip_against_corner();
  p.N_all(0, 0) = std::nan("");
  EXPECT_NE(solve_hfvc(p, s).message().find("non-finite"), std::string::npos);
  // A goal that moves the object into the table contradicts the contact mode.
  p = flip_against_corner();
  p.G = MatrixXd::Zero(2, 5);
  p.G(0, 1) = 1;
  p.G(1, 2) = 1;
  p.b_G = Eigen::Vector2d(0.05, 3.0);
  EXPECT_NE(solve_hfvc(p, s).message().find("contradicts"), std::string::npos);
}

}  // namespace
}  // namespace pivot
