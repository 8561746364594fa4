// Hybrid force-velocity control (HFVC) synthesis (paper appendix B.2; Hou & Mason, ICRA 2019).
//
// Two entry points:
//  * solve_hfvc(): the generic form. Generalized velocity v (n_v, the last n_a actuated), contact
//    rows N_all (the first n_velocity_rows are the mode's velocity constraints N v = 0, the rest
//    force-only rows such as sliding-friction directions), a goal G v = b_G, an external force F,
//    guards A λ ≤ b_A and A_eq λ = b_eq on the contact forces. It splits the actuated space into
//    n_av = rank([N; G]) − rank(N) velocity-controlled and n_af = n_a − n_av force-controlled
//    directions, picks the actuated velocity, and the force magnitudes by a QP under the guards and
//    quasi-static balance N_allᵀλ + f + F = 0 (f: zero on the unactuated part).
//  * HfvcSynthesizer (hfvc_shelf.hpp): the shelf front end of B.2 in the 6-D hand space.
// Both solve their optimisation steps with Ipopt.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "pivot/logs/status.hpp"

namespace pivot {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// A hybrid force-velocity command for the hand: the rows of T are an orthonormal basis of the
// hand's twist space ([linear; angular] in W); the first n_velocity rows are velocity-controlled
// with magnitudes eta (m/s, rad/s), the others force-controlled with magnitudes eta (N, N·m). So
// the desired twist is v_e = T_vᵀ η_v and the desired wrench f_e = T_fᵀ η_f.
struct HfvcCommand {
  int n_velocity = 6;
  Matrix6d T = Matrix6d::Identity();
  Vector6d eta = Vector6d::Zero();

  // Pure velocity control of the hand's translation (rotation held), m/s.
  [[nodiscard]] static HfvcCommand velocity(const Eigen::Vector3d& v_W);
  [[nodiscard]] Vector6d desired_twist() const;   // T_vᵀ η_v
  [[nodiscard]] Vector6d desired_wrench() const;  // T_fᵀ η_f
};

// The generic problem (see the file comment). Sizes: N_all n_λ × n_v, G n_g × n_v, b_G n_g, F n_v,
// A n_A × n_λ, b_A n_A, A_eq n_eq × n_λ, b_eq n_eq.
struct HfvcProblem {
  Eigen::MatrixXd N_all;
  int n_velocity_rows = 0;
  int n_actuated = 0;
  Eigen::MatrixXd G;
  Eigen::VectorXd b_G;
  Eigen::VectorXd F;
  Eigen::MatrixXd A;
  Eigen::VectorXd b_A;
  Eigen::MatrixXd A_eq;
  Eigen::VectorXd b_eq;
  // The force QP minimises ‖η_f‖² + lambda_regularisation·‖λ‖² (the latter makes λ unique).
  double lambda_regularisation = 1e-6;
};

struct HfvcSolution {
  int n_av = 0, n_af = 0;
  Eigen::MatrixXd T;             // n_a × n_a, orthonormal rows: n_av velocity, then n_af force
  Eigen::VectorXd v;             // n_v: the generalized velocity the command produces
  Eigen::VectorXd eta_v;         // n_av: velocity magnitudes
  Eigen::VectorXd eta_f;         // n_af: force magnitudes
  Eigen::VectorXd eta_reaction;  // n_av: forces the velocity-controlled directions carry
  Eigen::VectorXd lambda;        // n_λ: contact forces
  Eigen::VectorXd velocity_actuated;  // n_a: T_vᵀ η_v
  Eigen::VectorXd force_actuated;     // n_a: T_fᵀ η_f
  // Checks of the force QP's answer, computed from the returned point and multipliers.
  double kkt_stationarity = 0.0;  // inf-norm of ∇L
  double max_violation = 0.0;     // largest violated guard, balance or bound
  int iterations = 0;
  std::string solver_status;
};

namespace internal {
class IpoptQp;
}

// The linear solver inside Ipopt's interior-point steps: pivot's dense LDLᵀ with Bunch–Kaufman
// pivoting (the default: these KKT systems have tens of rows, and MUMPS' set-up per call costs
// more than the factorization), or Debian's MUMPS, kept as the reference.
enum class IpoptLinearSolver { kDense, kMumps };

// Solves generic problems, keeping one Ipopt instance (and its last solution, for warm starts)
// between calls. Moves; does not copy; not for two threads at once (solvers in different threads
// run in parallel with the dense linear solver, and take turns with MUMPS).
class HfvcSolver {
 public:
  explicit HfvcSolver(IpoptLinearSolver linear_solver = IpoptLinearSolver::kDense);
  ~HfvcSolver();
  HfvcSolver(const HfvcSolver&) = delete;
  HfvcSolver& operator=(const HfvcSolver&) = delete;
  HfvcSolver(HfvcSolver&&) noexcept;
  HfvcSolver& operator=(HfvcSolver&&) noexcept;

  // Errors (with a reason): inconsistent sizes, non-finite entries, a goal that contradicts the
  // contact constraints, a goal that needs an unactuated motion the hand cannot drive, a force QP
  // that Ipopt reports infeasible or unconverged (solution then holds what was found).
  [[nodiscard]] logs::Status solve(const HfvcProblem& problem, HfvcSolution& solution);

 private:
  std::unique_ptr<internal::IpoptQp> qp_;
};

// The same with a solver of its own.
[[nodiscard]] logs::Status solve_hfvc(const HfvcProblem& problem, HfvcSolution& solution);

// Numerical rank by SVD with a relative tolerance (shared with the tests).
[[nodiscard]] int numerical_rank(const Eigen::MatrixXd& M, double tolerance = 1e-9);

}  // namespace pivot
