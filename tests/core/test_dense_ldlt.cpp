// pivot's dense LDLᵀ (core/src/dense_ldlt.hpp) against Eigen's eigen-decomposition (inertia) and
// residuals (solves); Ipopt through it against Ipopt through MUMPS on the same QPs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "dense_ldlt.hpp"
#include "ipopt_qp.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using pivot::internal::LdltInertia;
using pivot::internal::LdltView;

// Storage for one factorization, and the view on it.
struct Factor {
  explicit Factor(const MatrixXd& A)
      : n(static_cast<int>(A.rows())),
        a(A.data(), A.data() + A.size()),
        perm(n),
        block(n),
        scratch(n),
        extent(2 * n),
        row_scale(n),
        scale(n),
        work(n) {}
  // Without scaling, or (scaled) with the equilibration's S kept for the solve.
  LdltView view(bool scaled = false) {
    LdltView v;
    v.n = n;
    v.a = a.data();
    v.perm = perm.data();
    v.block = block.data();
    v.scratch = scratch.data();
    v.row_scale = row_scale.data();
    v.extent = extent.data();
    v.scale = scaled ? scale.data() : nullptr;
    return v;
  }
  int n;
  std::vector<double> a;
  std::vector<int> perm, block, scratch, extent;
  std::vector<double> row_scale, scale, work;
};

LdltInertia eigen_inertia(const MatrixXd& A) {
  const VectorXd lambda = Eigen::SelfAdjointEigenSolver<MatrixXd>(A).eigenvalues();
  const double tol = 1e-9 * std::max(1.0, lambda.cwiseAbs().maxCoeff());
  LdltInertia in;
  for (int i = 0; i < lambda.size(); ++i) {
    if (lambda[i] > tol)
      ++in.positive;
    else if (lambda[i] < -tol)
      ++in.negative;
    else
      ++in.zero;
  }
  return in;
}

MatrixXd random_symmetric(int n, std::mt19937& rng, double sparsity = 0.0) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit;
  MatrixXd A(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = j; i < n; ++i) A(i, j) = A(j, i) = unit(rng) < sparsity ? 0.0 : normal(rng);
  return A;
}

// An interior-point KKT matrix: [H + Σ, Jᵀ; J, −δ I], H positive semidefinite.
MatrixXd kkt(int n, int m, std::mt19937& rng, double delta) {
  std::normal_distribution<double> normal;
  const MatrixXd R = MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
  const MatrixXd J = MatrixXd::NullaryExpr(m, n, [&] { return normal(rng); });
  MatrixXd K = MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = R * R.transpose() / n + 1e-2 * MatrixXd::Identity(n, n);
  K.bottomLeftCorner(m, n) = J;
  K.topRightCorner(n, m) = J.transpose();
  K.bottomRightCorner(m, m) = -delta * MatrixXd::Identity(m, m);
  return K;
}

void expect_solves(const MatrixXd& A, const char* what) {
  Factor f(A);
  const LdltInertia in = ldlt_factor(f.view());
  const LdltInertia want = eigen_inertia(A);
  if (want.zero > 0) {  // a sparse random matrix can be singular: it must be flagged so
    EXPECT_GT(in.zero, 0) << what;
    return;
  }
  EXPECT_EQ(in.negative, want.negative) << what;
  EXPECT_EQ(in.positive, want.positive) << what;
  EXPECT_EQ(in.zero, 0) << what;
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  const VectorXd b = VectorXd::NullaryExpr(A.rows(), [&] { return normal(rng); });
  VectorXd x = b;
  ldlt_solve(f.view(), x.data(), f.work.data());
  const double scale = A.cwiseAbs().maxCoeff() * x.cwiseAbs().maxCoeff() + b.cwiseAbs().maxCoeff();
  EXPECT_LT((A * x - b).cwiseAbs().maxCoeff() / scale, 1e-12) << what;
}

TEST(DenseLdlt, RandomIndefiniteMatricesSolveWithTheRightInertia) {
  std::mt19937 rng(1);
  for (const int n : {1, 2, 3, 4, 5, 8, 17, 40, 100})
    for (int trial = 0; trial < 5; ++trial)
      expect_solves(random_symmetric(n, rng, trial % 2 ? 0.7 : 0.0), "random");
}

TEST(DenseLdlt, SaddlePointsNeedTwoByTwoPivots) {
  // [0 B; Bᵀ 0] has a zero diagonal: only 2 × 2 pivots work. Inertia (k, k).
  std::mt19937 rng(2);
  std::normal_distribution<double> normal;
  for (const int k : {1, 2, 6, 20}) {
    const MatrixXd B = MatrixXd::NullaryExpr(k, k, [&] { return normal(rng); });
    MatrixXd A = MatrixXd::Zero(2 * k, 2 * k);
    A.topRightCorner(k, k) = B;
    A.bottomLeftCorner(k, k) = B.transpose();
    Factor f(A);
    const LdltInertia in = ldlt_factor(f.view());
    EXPECT_EQ(in.positive, k);
    EXPECT_EQ(in.negative, k);
    int two_by_two = 0;
    for (int i = 0; i < 2 * k; ++i) two_by_two += f.block[i] == 2 ? 1 : 0;
    EXPECT_GT(two_by_two, 0);
    expect_solves(A, "saddle");
  }
}

TEST(DenseLdlt, KktMatricesHaveInertiaNPlusMMinus) {
  std::mt19937 rng(3);
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{3, 1}, {10, 4}, {30, 20}, {60, 40}}) {
    const MatrixXd K = kkt(n, m, rng, 0.0);
    Factor f(K);
    const LdltInertia in = ldlt_factor(f.view());
    EXPECT_EQ(in.positive, n);
    EXPECT_EQ(in.negative, m);
    expect_solves(K, "kkt");
  }
}

TEST(DenseLdlt, DependentConstraintsAreSingularUntilRegularised) {
  std::mt19937 rng(4);
  MatrixXd K = kkt(8, 4, rng, 0.0);
  // Constraint row 3 = row 1 + 2·row 2: the KKT matrix is singular.
  const Eigen::RowVectorXd dependent = K.block(9, 0, 1, 8) + 2 * K.block(10, 0, 1, 8);
  K.block(11, 0, 1, 8) = dependent;
  K.block(0, 11, 8, 1) = dependent.transpose();
  {
    Factor f(K);
    EXPECT_EQ(ldlt_factor(f.view()).zero, 1);
  }
  // With Ipopt's regularisation −δ_c on the constraint block it is not, and the inertia is (8, 4).
  K.bottomRightCorner(4, 4) = -1e-8 * MatrixXd::Identity(4, 4);
  Factor f(K);
  const LdltInertia in = ldlt_factor(f.view());
  EXPECT_EQ(in.zero, 0);
  EXPECT_EQ(in.positive, 8);
  EXPECT_EQ(in.negative, 4);
}

TEST(DenseLdlt, EquilibratedSolveOfABadlyScaledKkt) {
  // Barrier terms from 10⁻⁸ to 10¹⁰ on the diagonal, as near an interior point's solution: the
  // scaled factorization keeps the inertia and solves to a small componentwise residual.
  std::mt19937 rng(11);
  MatrixXd K = kkt(12, 5, rng, 0.0);
  for (int i = 0; i < 12; ++i) K(i, i) += std::pow(10.0, -8 + 18.0 * i / 11);
  Factor f(K);
  pivot::internal::ldlt_equilibrate(f.view(true));
  const LdltInertia in = ldlt_factor(f.view(true));
  EXPECT_EQ(in.positive, 12);
  EXPECT_EQ(in.negative, 5);
  EXPECT_EQ(in.zero, 0);
  const VectorXd b = VectorXd::LinSpaced(17, -1.0, 1.0);
  VectorXd x = b;
  ldlt_solve(f.view(true), x.data(), f.work.data());
  // Componentwise: |K x − b| ≤ c (|K| |x| + |b|) row by row.
  const VectorXd bound = K.cwiseAbs() * x.cwiseAbs() + b.cwiseAbs();
  EXPECT_LT(((K * x - b).cwiseAbs().array() / bound.array()).maxCoeff(), 1e-12);
}

TEST(DenseLdlt, ZeroMatrixIsAllZeroPivots) {
  Factor f(MatrixXd::Zero(4, 4));
  EXPECT_EQ(ldlt_factor(f.view()).zero, 4);
}

TEST(DenseLdlt, FactorAndSolveAllocateNothing) {
  std::mt19937 rng(5);
  const MatrixXd K = kkt(20, 10, rng, 0.0);
  Factor f(K);
  VectorXd x = VectorXd::Ones(30);
  const long before = g_allocations.load();
  ldlt_factor(f.view());
  ldlt_solve(f.view(), x.data(), f.work.data());
  EXPECT_EQ(g_allocations.load(), before);
}

// A random strictly convex QP with equalities, two-sided inequalities and bounds, feasible at x0.
pivot::internal::QpProblem random_qp(int n, int m_eq, int m_in, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  pivot::internal::QpProblem p;
  p.resize(n, m_eq + m_in);
  const MatrixXd R = MatrixXd::NullaryExpr(n, n, [&] { return normal(rng); });
  p.H = R * R.transpose() / n + 0.1 * MatrixXd::Identity(n, n);
  p.g = VectorXd::NullaryExpr(n, [&] { return normal(rng); });
  p.C = MatrixXd::NullaryExpr(m_eq + m_in, n, [&] { return normal(rng); });
  const VectorXd x0 = 0.3 * VectorXd::NullaryExpr(n, [&] { return normal(rng); });
  const VectorXd c0 = p.C * x0;
  for (int i = 0; i < m_eq; ++i) p.c_lower[i] = p.c_upper[i] = c0[i];
  for (int i = m_eq; i < m_eq + m_in; ++i) {
    p.c_lower[i] = c0[i] - 0.2;
    if (i % 2) p.c_upper[i] = c0[i] + 0.1;
  }
  for (int i = 0; i < n; i += 3) p.x_lower[i] = x0[i] - 0.5;
  return p;
}

TEST(IpoptDenseSolver, SameSolutionsAsMumps) {
  std::mt19937 rng(6);
  pivot::internal::IpoptQp dense(pivot::internal::qp_options(pivot::IpoptLinearSolver::kDense));
  pivot::internal::IpoptQp mumps(pivot::internal::qp_options(pivot::IpoptLinearSolver::kMumps));
  for (const auto& [n, eq, in] :
       std::vector<std::tuple<int, int, int>>{{2, 1, 0}, {6, 2, 5}, {15, 3, 12}, {40, 6, 30}}) {
    for (int trial = 0; trial < 3; ++trial) {
      const auto qp = random_qp(n, eq, in, rng);
      pivot::internal::QpResult a, b;
      const long f0 = pivot::internal::dense_factorizations();
      dense.solve(qp, a);
      const long f1 = pivot::internal::dense_factorizations();
      mumps.solve(qp, b);
      // Ipopt factored through the dense solver (once per iteration at least), and through MUMPS
      // when told to.
      EXPECT_GE(f1 - f0, a.iterations);
      EXPECT_EQ(pivot::internal::dense_factorizations(), f1);
      ASSERT_TRUE(a.converged) << a.status << " n " << n;
      ASSERT_TRUE(b.converged) << b.status;
      EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-6) << "n " << n;
      EXPECT_LT(pivot::internal::qp_stationarity(qp, a), 1e-6);
      EXPECT_LT(pivot::internal::qp_violation(qp, a.x), 1e-8);
    }
  }
}

TEST(IpoptDenseSolver, RedundantEqualitiesStillSolve) {
  // Two copies of one equality: Ipopt's KKT matrix is singular, our factorization says so, and
  // Ipopt regularises and converges, as it does through MUMPS.
  std::mt19937 rng(8);
  auto qp = random_qp(5, 2, 2, rng);
  qp.C.row(1) = qp.C.row(0);
  qp.c_lower[1] = qp.c_upper[1] = qp.c_lower[0];
  pivot::internal::IpoptQp dense(pivot::internal::qp_options(pivot::IpoptLinearSolver::kDense));
  pivot::internal::IpoptQp mumps(pivot::internal::qp_options(pivot::IpoptLinearSolver::kMumps));
  pivot::internal::QpResult a, b;
  dense.solve(qp, a);
  mumps.solve(qp, b);
  ASSERT_TRUE(a.converged) << a.status;
  ASSERT_TRUE(b.converged) << b.status;
  EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(IpoptDenseSolver, InfeasibleProblemIsReported) {
  pivot::internal::QpProblem qp;
  qp.resize(2, 2);
  qp.H.setIdentity();
  qp.C << 1, 1, 1, 1;
  qp.c_lower << 1, -1e20;
  qp.c_upper << 1e20, -1;  // x1 + x2 ≥ 1 and ≤ −1
  pivot::internal::IpoptQp dense(pivot::internal::qp_options(pivot::IpoptLinearSolver::kDense));
  pivot::internal::QpResult r;
  dense.solve(qp, r);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.status, "infeasible problem");
}

TEST(IpoptQp, AnOptionsFileInTheWorkingDirectoryIsIgnored) {
  // Ipopt reads ./ipopt.opt by default; pivot's solves must not depend on where they run.
  const std::filesystem::path dir = std::filesystem::path(PIVOT_TEST_SCRATCH_DIR) / "ipopt_opt";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ipopt.opt") << "max_iter 0\nlinear_solver ma57\n";
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  std::mt19937 rng(10);
  const auto qp = random_qp(6, 2, 4, rng);
  pivot::internal::IpoptQp solver;
  pivot::internal::QpResult r;
  solver.solve(qp, r);
  std::filesystem::current_path(before);
  EXPECT_TRUE(r.converged) << r.status;
  EXPECT_GT(r.iterations, 0);
}

TEST(IpoptDenseSolver, SolvesInParallelThreadsMatchSequentialOnes) {
  // Dense solves take no lock: two threads, each with its own solver, must get bit-identical
  // answers to the same solves done one after the other.
  std::mt19937 rng(9);
  std::vector<pivot::internal::QpProblem> problems;
  for (int i = 0; i < 40; ++i) problems.push_back(random_qp(6 + i % 9, 1 + i % 3, 4 + i % 5, rng));
  const auto solve_all = [&problems](std::vector<Eigen::VectorXd>& out) {
    pivot::internal::IpoptQp solver;
    pivot::internal::QpResult r;
    out.clear();
    for (int round = 0; round < 3; ++round)
      for (const auto& p : problems) {
        solver.solve(p, r);
        out.push_back(r.converged ? r.x : Eigen::VectorXd());
      }
  };
  std::vector<Eigen::VectorXd> sequential, a, b;
  solve_all(sequential);
  std::thread ta([&] { solve_all(a); });
  std::thread tb([&] { solve_all(b); });
  ta.join();
  tb.join();
  ASSERT_EQ(a.size(), sequential.size());
  ASSERT_EQ(b.size(), sequential.size());
  for (std::size_t i = 0; i < sequential.size(); ++i) {
    ASSERT_GT(sequential[i].size(), 0) << i;
    EXPECT_EQ(a[i], sequential[i]) << i;
    EXPECT_EQ(b[i], sequential[i]) << i;
  }
}

}  // namespace
