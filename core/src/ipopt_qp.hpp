// A small convex QP solved by Ipopt: the one place pivot talks to Ipopt, so its headers stay in
// ipopt_qp.cpp. The problem's structure is handed over once per pattern: the Hessian and the
// constraint Jacobian are constant (Ipopt is told so), their sparsity is read from the nonzero
// entries, and a call with the same dimensions and pattern as the last one re-solves through
// Ipopt's ReOptimizeTNLP, warm-started from the last primal-dual solution.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "pivot/hfvc.hpp"

namespace pivot::internal {

// min ½ xᵀHx + gᵀx  s.t.  c_lower ≤ C x ≤ c_upper,  x_lower ≤ x ≤ x_upper.
// Equalities have c_lower == c_upper; ±infinity (or |bound| ≥ 1e19) means no bound.
struct QpProblem {
  Eigen::MatrixXd H;  // n × n, symmetric positive semidefinite
  Eigen::VectorXd g;
  Eigen::MatrixXd C;  // m × n
  Eigen::VectorXd c_lower, c_upper;
  Eigen::VectorXd x_lower, x_upper;

  void resize(int n, int m);  // zeroes everything, bounds free
};

struct QpResult {
  bool converged = false;
  std::string status;  // Ipopt's return status, as text
  int iterations = 0;
  double objective = 0.0;
  Eigen::VectorXd x;
  Eigen::VectorXd y;  // constraint multipliers: ∇f + Cᵀy − z_L + z_U = 0 at the solution
  Eigen::VectorXd z_lower, z_upper;
  bool warm_started = false;
};

// KKT residual (stationarity, inf-norm) and the largest violation of any constraint or bound of
// `result` on `problem`: a check independent of the solver's own termination test.
double qp_stationarity(const QpProblem& problem, const QpResult& result);
double qp_violation(const QpProblem& problem, const Eigen::VectorXd& x);

struct QpOptions {
  double tolerance = 1e-9;  // Ipopt's tol
  int max_iterations = 200;
  bool warm_start = true;
  // pivot's dense LDLᵀ (dense_ldlt.hpp, handed to Ipopt as its MA27) or MUMPS.
  IpoptLinearSolver linear_solver = IpoptLinearSolver::kDense;
};

// How many factorizations Ipopt has had the dense solver do in this process (for tests).
long dense_factorizations();

inline QpOptions qp_options(IpoptLinearSolver linear_solver) {
  QpOptions options;
  options.linear_solver = linear_solver;
  return options;
}

// Owns one IpoptApplication, initialised once. Not copyable; not for two threads at once. Solves
// of different instances run in parallel with the dense solver, and are serialised process-wide
// with MUMPS (its sequential build is not thread-safe).
class IpoptQp {
 public:
  explicit IpoptQp(QpOptions options = {});
  ~IpoptQp();
  IpoptQp(const IpoptQp&) = delete;
  IpoptQp& operator=(const IpoptQp&) = delete;
  IpoptQp(IpoptQp&&) noexcept;
  IpoptQp& operator=(IpoptQp&&) noexcept;

  // Solves `problem`; result.converged is false (with Ipopt's status) when Ipopt did not reach
  // its tolerance. The problem is read, not kept.
  void solve(const QpProblem& problem, QpResult& result);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pivot::internal
