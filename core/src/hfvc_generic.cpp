// The generic HFVC form (hfvc.hpp): velocity/force split by null spaces, force magnitudes by an
// Ipopt QP.
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "ipopt_qp.hpp"
#include "pivot/hfvc.hpp"

namespace pivot {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using logs::Status;

constexpr double kRankTolerance = 1e-9;

bool finite(const MatrixXd& M) { return M.allFinite(); }

Status check_sizes(const HfvcProblem& p) {
  const auto n_v = p.N_all.cols();
  const auto n_l = p.N_all.rows();
  if (n_v == 0) return Status::error("HFVC problem: N_all has no columns (no velocity)");
  if (p.n_actuated <= 0 || p.n_actuated > n_v)
    return Status::error("HFVC problem: n_actuated " + std::to_string(p.n_actuated) +
                         " outside 1.." + std::to_string(n_v));
  if (p.n_velocity_rows < 0 || p.n_velocity_rows > n_l)
    return Status::error("HFVC problem: n_velocity_rows " + std::to_string(p.n_velocity_rows) +
                         " outside 0.." + std::to_string(n_l));
  if (p.G.cols() != n_v || p.G.rows() == 0 || p.b_G.size() != p.G.rows())
    return Status::error("HFVC problem: G must be n_g × " + std::to_string(n_v) +
                         " with n_g ≥ 1 and b_G of n_g entries");
  if (p.F.size() != n_v)
    return Status::error("HFVC problem: F has " + std::to_string(p.F.size()) +
                         " entries, expected " + std::to_string(n_v));
  if ((p.A.rows() > 0 && p.A.cols() != n_l) || p.b_A.size() != p.A.rows())
    return Status::error("HFVC problem: A must be n_A × " + std::to_string(n_l) +
                         " with b_A of n_A entries");
  if ((p.A_eq.rows() > 0 && p.A_eq.cols() != n_l) || p.b_eq.size() != p.A_eq.rows())
    return Status::error("HFVC problem: A_eq must be n_eq × " + std::to_string(n_l) +
                         " with b_eq of n_eq entries");
  if (!finite(p.N_all) || !finite(p.G) || !p.b_G.allFinite() || !p.F.allFinite() || !finite(p.A) ||
      !p.b_A.allFinite() || !finite(p.A_eq) || !p.b_eq.allFinite())
    return Status::error("HFVC problem: non-finite entry in N_all, G, b_G, F or the guards");
  return Status::ok();
}

// Orthonormal basis of the null space of M (columns), n × (n − rank).
MatrixXd null_space(const MatrixXd& M, int n) {
  if (M.rows() == 0) return MatrixXd::Identity(n, n);
  Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeFullV);
  svd.setThreshold(kRankTolerance);
  const int r = static_cast<int>(svd.rank());
  return svd.matrixV().rightCols(n - r);
}

// Orthonormal basis (columns) of the column space of M, and of its orthogonal complement.
void column_space(const MatrixXd& M, MatrixXd& basis, MatrixXd& complement) {
  Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeFullU);
  svd.setThreshold(kRankTolerance);
  const int r = static_cast<int>(svd.rank());
  basis = svd.matrixU().leftCols(r);
  complement = svd.matrixU().rightCols(M.rows() - r);
}

// Velocity part: T (rows: velocity then force directions) and the generalized velocity v.
Status split_directions(const HfvcProblem& p, HfvcSolution& s) {
  const int n_v = static_cast<int>(p.N_all.cols());
  const int n_a = p.n_actuated;
  const MatrixXd N = p.N_all.topRows(p.n_velocity_rows);
  MatrixXd NG(N.rows() + p.G.rows(), n_v);
  NG << N, p.G;
  s.n_av = numerical_rank(NG) - numerical_rank(N);
  s.n_af = n_a - s.n_av;

  // The velocity: least-norm solution of N v = 0, G v = b_G, which must be consistent.
  VectorXd rhs = VectorXd::Zero(NG.rows());
  rhs.tail(p.G.rows()) = p.b_G;
  s.v = NG.completeOrthogonalDecomposition().solve(rhs);
  const double residual = (NG * s.v - rhs).norm();
  if (residual > 1e-7 * (1.0 + rhs.norm()))
    return Status::error("HFVC: the goal G v = b_G contradicts the contact constraints (residual " +
                         std::to_string(residual) + ")");

  // Directions to control: within the free motions U = null(N), the goal sees the row space of
  // G U; the actuated velocities c with A_Uᵀ c spanning it are the least-norm ones.
  const MatrixXd U = null_space(N, n_v);
  const MatrixXd A_U = U.bottomRows(n_a);
  const MatrixXd GU = p.G * U;
  MatrixXd C(n_a, 0);
  if (s.n_av > 0) {
    Eigen::JacobiSVD<MatrixXd> svd(GU, Eigen::ComputeFullV);
    svd.setThreshold(kRankTolerance);
    const MatrixXd V_r = svd.matrixV().leftCols(s.n_av);
    const MatrixXd A_Ut = A_U.transpose();
    C = A_Ut.completeOrthogonalDecomposition().solve(V_r);
    const double miss = (A_Ut * C - V_r).norm();
    if (miss > 1e-6)
      return Status::error(
          "HFVC: the goal needs a motion of the unactuated coordinates that no actuated velocity "
          "drives (mismatch " +
          std::to_string(miss) + ")");
  }
  MatrixXd T_v, T_f;
  column_space(C, T_v, T_f);
  if (T_v.cols() != s.n_av) return Status::error("HFVC: velocity directions lost rank");
  s.T.resize(n_a, n_a);
  s.T << T_v.transpose(), T_f.transpose();
  s.eta_v = T_v.transpose() * s.v.tail(n_a);
  s.velocity_actuated = T_v * s.eta_v;
  return Status::ok();
}

// Force part: min ‖η_f‖² + ε‖λ‖² under balance and the guards; x = [λ; η_reaction; η_f].
void build_force_qp(const HfvcProblem& p, const HfvcSolution& s, internal::QpProblem& qp) {
  const int n_v = static_cast<int>(p.N_all.cols());
  const int n_l = static_cast<int>(p.N_all.rows());
  const int n_a = p.n_actuated;
  const int n_A = static_cast<int>(p.A.rows());
  const int n_eq = static_cast<int>(p.A_eq.rows());
  qp.resize(n_l + n_a, n_v + n_A + n_eq);
  qp.H.diagonal().head(n_l).setConstant(2.0 * p.lambda_regularisation);
  qp.H.diagonal().tail(s.n_af).setConstant(2.0);
  // Balance: N_allᵀλ + S_aᵀ Tᵀ η = −F.
  qp.C.block(0, 0, n_v, n_l) = p.N_all.transpose();
  qp.C.block(n_v - n_a, n_l, n_a, n_a) = s.T.transpose();
  qp.c_lower.head(n_v) = -p.F;
  qp.c_upper.head(n_v) = -p.F;
  // Guards.
  if (n_A > 0) {
    qp.C.block(n_v, 0, n_A, n_l) = p.A;
    qp.c_upper.segment(n_v, n_A) = p.b_A;
  }
  if (n_eq > 0) {
    qp.C.block(n_v + n_A, 0, n_eq, n_l) = p.A_eq;
    qp.c_lower.tail(n_eq) = p.b_eq;
    qp.c_upper.tail(n_eq) = p.b_eq;
  }
  // Entries below 1e-14 are structural zeros for Ipopt's pattern.
  qp.C = qp.C.unaryExpr([](double x) { return std::abs(x) < 1e-14 ? 0.0 : x; });
}

}  // namespace

Vector6d HfvcCommand::desired_twist() const {
  return T.topRows(n_velocity).transpose() * eta.head(n_velocity);
}

Vector6d HfvcCommand::desired_wrench() const {
  return T.bottomRows(6 - n_velocity).transpose() * eta.tail(6 - n_velocity);
}

HfvcCommand HfvcCommand::velocity(const Eigen::Vector3d& v_W) {
  HfvcCommand command;
  command.eta.head<3>() = v_W;
  return command;
}

int numerical_rank(const Eigen::MatrixXd& M, double tolerance) {
  if (M.rows() == 0 || M.cols() == 0) return 0;
  Eigen::JacobiSVD<MatrixXd> svd(M);
  const auto& sv = svd.singularValues();
  const double limit = tolerance * std::max(1.0, sv(0));
  int r = 0;
  for (int i = 0; i < sv.size(); ++i) r += sv(i) > limit ? 1 : 0;
  return r;
}

HfvcSolver::HfvcSolver(IpoptLinearSolver linear_solver)
    : qp_(std::make_unique<internal::IpoptQp>(internal::qp_options(linear_solver))) {}
HfvcSolver::~HfvcSolver() = default;
HfvcSolver::HfvcSolver(HfvcSolver&&) noexcept = default;
HfvcSolver& HfvcSolver::operator=(HfvcSolver&&) noexcept = default;

Status HfvcSolver::solve(const HfvcProblem& problem, HfvcSolution& solution) {
  PIVOT_RETURN_IF_ERROR(check_sizes(problem));
  PIVOT_RETURN_IF_ERROR(split_directions(problem, solution));
  internal::QpProblem qp;
  build_force_qp(problem, solution, qp);
  internal::QpResult result;
  qp_->solve(qp, result);
  const int n_l = static_cast<int>(problem.N_all.rows());
  solution.iterations = result.iterations;
  solution.solver_status = result.status;
  if (result.x.size() != qp.H.rows())
    return Status::error("HFVC force QP: Ipopt returned no point (" + result.status + ")");
  solution.lambda = result.x.head(n_l);
  solution.eta_reaction = result.x.segment(n_l, solution.n_av);
  solution.eta_f = result.x.tail(solution.n_af);
  solution.force_actuated = solution.T.bottomRows(solution.n_af).transpose() * solution.eta_f;
  solution.kkt_stationarity = internal::qp_stationarity(qp, result);
  solution.max_violation = internal::qp_violation(qp, result.x);
  if (!result.converged) return Status::error("HFVC force QP did not converge: " + result.status);
  return Status::ok();
}

Status solve_hfvc(const HfvcProblem& problem, HfvcSolution& solution) {
  HfvcSolver solver;
  return solver.solve(problem, solution);
}

}  // namespace pivot
