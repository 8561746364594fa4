// The QP front of Ipopt (ipopt_qp.hpp).
#include "ipopt_qp.hpp"

#include <HSLLoader.h>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <vector>

#include "dense_ldlt.hpp"

namespace pivot::internal {
namespace {

constexpr double kInfinity = 1e19;  // Ipopt's default nlp_upper_bound_inf

// Debian's MUMPS is the sequential build, whose stand-in MPI keeps global state: two solves at
// once in one process fail ("MPI_PACK_SIZE should not be called"). MUMPS solves are serialised
// here; dense ones run in parallel.
std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

// pivot's dense LDLᵀ (dense_ldlt.hpp) behind Ipopt's MA27 interface. Ipopt calls MA27 through
// function pointers that its HSL loader fills; LSL_setMA27 fills them with these. The arrays
// are Ipopt's, sized from what the analysis asks for:
//   IKEEP (3n): the static order (rows by ascending count of entries) and its inverse;
//   A (nz + n² + 2n): the triplet values, then the factor, scratch, the equilibration;
//   IW (3 + 5n): n, the factor's offset in A, spare, the pivot order, the blocks, scratch, the
//   columns' extents.
// Ipopt frees them. The factorization is dense: problems past kDenseMaxRows are refused.
constexpr ipfint kDenseMaxRows = 2000;

std::atomic<long> g_dense_factorizations{0};

ipfint dense_real_space(ipfint n, ipfint nz) { return nz + n * n + 2 * n; }
ipfint dense_int_space(ipfint n) { return 3 + 5 * n; }

LdltView dense_view(ipfint n, ipfint offset, double* a, ipfint* iw) {
  LdltView v;
  v.n = n;
  v.a = a + offset;
  v.row_scale = v.a + static_cast<std::size_t>(n) * n;
  v.scale = v.row_scale + n;
  v.perm = iw + 3;
  v.block = iw + 3 + n;
  v.scratch = iw + 3 + 2 * n;
  v.extent = iw + 3 + 3 * n;
  return v;
}

// Ruiz equilibration from the triplets (O(nz) a sweep, not O(n²)): `scale` gets S, in the
// analysis' order; `largest` is n doubles of scratch.
void equilibrate_triplets(ipfint n, ipfint nz, const ipfint* irn, const ipfint* icn,
                          const double* values, const ipfint* inverse, double* largest,
                          double* scale) {
  constexpr int kSweeps = 3;
  std::fill(scale, scale + n, 1.0);
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    std::fill(largest, largest + n, 0.0);
    for (ipfint k = 0; k < nz; ++k) {
      const ipfint i = inverse[irn[k] - 1], j = inverse[icn[k] - 1];
      const double a = std::abs(values[k]) * scale[i] * scale[j];
      largest[i] = std::max(largest[i], a);
      largest[j] = std::max(largest[j], a);
    }
    for (ipfint i = 0; i < n; ++i)
      if (largest[i] > 0.0) scale[i] /= std::sqrt(largest[i]);
  }
}

extern "C" void dense_ma27id(ipfint* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

// Analysis: checks the pattern, orders rows by their count of entries (slack rows first, so
// their elimination fills nothing), and says how much space the factorization needs.
extern "C" void dense_ma27ad(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, ipfint*,
                             ipfint*, ipfint* ikeep, ipfint* iw1, ipfint* nsteps, ipfint*, ipfint*,
                             double*, ipfint* info, double* ops) {
  std::fill(info, info + 20, 0);
  *ops = 0.0;
  if (*n < 1 || *n > kDenseMaxRows) {
    info[0] = -1;  // MA27: N out of range
    info[1] = *n;
    return;
  }
  if (*nz < 0) {
    info[0] = -2;  // MA27: NZ out of range
    info[1] = *nz;
    return;
  }
  ipfint* count = iw1;
  std::fill(count, count + *n, 0);
  for (ipfint k = 0; k < *nz; ++k) {
    if (irn[k] < 1 || irn[k] > *n || icn[k] < 1 || icn[k] > *n) {
      info[0] = 1;  // MA27: an index out of range
      info[1] = k + 1;
      return;
    }
    ++count[irn[k] - 1];
    if (irn[k] != icn[k]) ++count[icn[k] - 1];
  }
  ipfint* order = ikeep;
  ipfint* inverse = ikeep + *n;
  for (ipfint i = 0; i < *n; ++i) order[i] = i;
  std::sort(order, order + *n, [count](ipfint a, ipfint b) {
    return count[a] != count[b] ? count[a] < count[b] : a < b;
  });
  for (ipfint i = 0; i < *n; ++i) inverse[order[i]] = i;
  *nsteps = *n;
  info[4] = dense_real_space(*n, *nz);
  info[5] = dense_int_space(*n);
}

// Factorization: the triplets (entries (i, j) and (j, i) are one entry, duplicates add up) into
// the dense matrix in the analysis' order, then LDLᵀ. Reports too little space (−3, −4), a
// singular matrix (3, with the rank) and the number of negative eigenvalues (INFO(15)).
extern "C" void dense_ma27bd(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, double* a,
                             ipfint* la, ipfint* iw, ipfint* liw, ipfint* ikeep, ipfint*,
                             ipfint* maxfrt, ipfint*, ipfint*, double*, ipfint* info) {
  std::fill(info, info + 20, 0);
  if (*liw < dense_int_space(*n)) {
    info[0] = -3;
    info[1] = dense_int_space(*n);
    return;
  }
  if (*la < dense_real_space(*n, *nz)) {
    info[0] = -4;
    info[1] = dense_real_space(*n, *nz);
    return;
  }
  const ipfint* order = ikeep;
  const ipfint* inverse = ikeep + *n;
  iw[0] = *n;
  iw[1] = *nz;
  iw[2] = 0;
  const LdltView v = dense_view(*n, *nz, a, iw);
  // S A S, dense, in the analysis' order (duplicates add up before scaling: the scale of an
  // entry depends only on its row and column).
  equilibrate_triplets(*n, *nz, irn, icn, a, inverse, v.row_scale, v.scale);
  std::fill(v.a, v.a + static_cast<std::size_t>(*n) * *n, 0.0);
  for (ipfint k = 0; k < *nz; ++k) {
    const std::size_t i = inverse[irn[k] - 1], j = inverse[icn[k] - 1];
    const double value = a[k] * v.scale[i] * v.scale[j];
    v.a[j * *n + i] += value;
    if (i != j) v.a[i * *n + j] += value;
  }
  const LdltInertia inertia = ldlt_factor(v);
  g_dense_factorizations.fetch_add(1, std::memory_order_relaxed);
  // The pivot order and the equilibration, in Ipopt's numbering.
  for (ipfint k = 0; k < *n; ++k) v.perm[k] = order[v.perm[k]];
  for (ipfint i = 0; i < *n; ++i) v.row_scale[order[i]] = v.scale[i];
  std::copy(v.row_scale, v.row_scale + *n, v.scale);
  *maxfrt = *n;
  info[14] = inertia.negative;
  if (inertia.zero > 0) {
    info[0] = 3;  // MA27: the matrix is singular
    info[1] = *n - inertia.zero;
  }
}

extern "C" void dense_ma27cd(ipfint* n, double* a, ipfint*, ipfint* iw, ipfint*, double* w, ipfint*,
                             double* rhs, ipfint*, ipfint*, ipfint*, double*) {
  ldlt_solve(dense_view(*n, iw[1], a, iw), rhs, w);
}

// Hands the dense solver to Ipopt once per process, unless an HSL library already provides MA27.
void register_dense_solver() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!LSL_isMA27available()) LSL_setMA27(dense_ma27ad, dense_ma27bd, dense_ma27cd, dense_ma27id);
  });
}

double ipopt_bound(double value) {
  if (!std::isfinite(value)) return value > 0 ? 2 * kInfinity : -2 * kInfinity;
  return value;
}

// Nonzero pattern of a dense matrix, column-major triplets (lower triangle only if `lower`).
void pattern_of(const Eigen::MatrixXd& M, bool lower, std::vector<int>& rows,
                std::vector<int>& cols) {
  rows.clear();
  cols.clear();
  for (int j = 0; j < M.cols(); ++j)
    for (int i = lower ? j : 0; i < M.rows(); ++i)
      if (M(i, j) != 0.0) {
        rows.push_back(i);
        cols.push_back(j);
      }
}

// The TNLP Ipopt calls back into: reads the current problem, keeps the last primal-dual point.
class QpTnlp final : public Ipopt::TNLP {
 public:
  const QpProblem* problem = nullptr;
  std::vector<int> h_rows, h_cols, c_rows, c_cols;
  Eigen::VectorXd x, y, z_lower, z_upper;
  bool have_solution = false;
  bool warm = false;
  Ipopt::SolverReturn status = Ipopt::UNASSIGNED;
  double objective = 0.0;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = static_cast<Ipopt::Index>(problem->H.rows());
    m = static_cast<Ipopt::Index>(problem->C.rows());
    nnz_jac_g = static_cast<Ipopt::Index>(c_rows.size());
    nnz_h_lag = static_cast<Ipopt::Index>(h_rows.size());
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) {
      x_l[i] = ipopt_bound(problem->x_lower[i]);
      x_u[i] = ipopt_bound(problem->x_upper[i]);
    }
    for (int i = 0; i < m; ++i) {
      g_l[i] = ipopt_bound(problem->c_lower[i]);
      g_u[i] = ipopt_bound(problem->c_upper[i]);
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x0, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    const bool use_warm = warm && have_solution && x.size() == n && y.size() == m;
    if (init_x)
      for (int i = 0; i < n; ++i) x0[i] = use_warm ? x[i] : 0.0;
    if (init_z)
      for (int i = 0; i < n; ++i) {
        z_L[i] = use_warm ? z_lower[i] : 0.0;
        z_U[i] = use_warm ? z_upper[i] : 0.0;
      }
    if (init_lambda)
      for (int i = 0; i < m; ++i) lambda[i] = use_warm ? y[i] : 0.0;
    return true;
  }

  bool eval_f(Ipopt::Index n, const Ipopt::Number* x0, bool, Ipopt::Number& f) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x0, n);
    f = 0.5 * xv.dot(problem->H * xv) + problem->g.dot(xv);
    return true;
  }

  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x0, bool, Ipopt::Number* grad) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x0, n);
    Eigen::Map<Eigen::VectorXd>(grad, n) = problem->H * xv + problem->g;
    return true;
  }

  bool eval_g(Ipopt::Index n, const Ipopt::Number* x0, bool, Ipopt::Index m,
              Ipopt::Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> xv(x0, n);
    Eigen::Map<Eigen::VectorXd>(g, m) = problem->C * xv;
    return true;
  }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index nele,
                  Ipopt::Index* i_row, Ipopt::Index* j_col, Ipopt::Number* values) override {
    for (int k = 0; k < nele; ++k) {
      if (values == nullptr) {
        i_row[k] = c_rows[k];
        j_col[k] = c_cols[k];
      } else {
        values[k] = problem->C(c_rows[k], c_cols[k]);
      }
    }
    return true;
  }

  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index nele, Ipopt::Index* i_row,
              Ipopt::Index* j_col, Ipopt::Number* values) override {
    for (int k = 0; k < nele; ++k) {
      if (values == nullptr) {
        i_row[k] = h_rows[k];
        j_col[k] = h_cols[k];
      } else {
        values[k] = obj_factor * problem->H(h_rows[k], h_cols[k]);
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn s, Ipopt::Index n, const Ipopt::Number* x0,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number f,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    objective = f;
    x = Eigen::Map<const Eigen::VectorXd>(x0, n);
    z_lower = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    z_upper = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    y = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    have_solution = (s == Ipopt::SUCCESS || s == Ipopt::STOP_AT_ACCEPTABLE_POINT);
  }
};

std::string status_text(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "solved";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved to an acceptable level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible problem";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "search direction too small";
    case Ipopt::Diverging_Iterates:
      return "diverging iterates";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "maximum iterations exceeded";
    case Ipopt::Restoration_Failed:
      return "restoration failed";
    case Ipopt::Error_In_Step_Computation:
      return "error in step computation";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "not enough degrees of freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "invalid problem definition";
    case Ipopt::Invalid_Number_Detected:
      return "invalid number detected";
    default:
      return "Ipopt status " + std::to_string(static_cast<int>(status));
  }
}

}  // namespace

long dense_factorizations() { return g_dense_factorizations.load(std::memory_order_relaxed); }

void QpProblem::resize(int n, int m) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  H.setZero(n, n);
  g.setZero(n);
  C.setZero(m, n);
  c_lower.setConstant(m, -inf);
  c_upper.setConstant(m, inf);
  x_lower.setConstant(n, -inf);
  x_upper.setConstant(n, inf);
}

double qp_stationarity(const QpProblem& p, const QpResult& r) {
  if (r.x.size() != p.H.rows()) return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd grad = p.H * r.x + p.g + p.C.transpose() * r.y - r.z_lower + r.z_upper;
  return grad.size() ? grad.cwiseAbs().maxCoeff() : 0.0;
}

double qp_violation(const QpProblem& p, const Eigen::VectorXd& x) {
  double worst = 0.0;
  const Eigen::VectorXd c = p.C * x;
  for (int i = 0; i < c.size(); ++i)
    worst = std::max({worst, p.c_lower[i] - c[i], c[i] - p.c_upper[i]});
  for (int i = 0; i < x.size(); ++i)
    worst = std::max({worst, p.x_lower[i] - x[i], x[i] - p.x_upper[i]});
  return worst;
}

struct IpoptQp::Impl {
  QpOptions options;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<QpTnlp> tnlp;
  bool solved_once = false;
  int last_n = -1, last_m = -1;
};

IpoptQp::IpoptQp(QpOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->app = IpoptApplicationFactory();
  auto opts = impl_->app->Options();
  opts->SetIntegerValue("print_level", 0);
  opts->SetStringValue("sb", "yes");
  opts->SetNumericValue("tol", options.tolerance);
  opts->SetIntegerValue("max_iter", options.max_iterations);
  // A convex QP: the derivatives are constant, so Ipopt evaluates them once per solve. (Mehrotra's
  // predictor-corrector took more iterations than the default on pivot's problems.)
  opts->SetStringValue("hessian_constant", "yes");
  opts->SetStringValue("jac_c_constant", "yes");
  opts->SetStringValue("jac_d_constant", "yes");
  opts->SetNumericValue("bound_relax_factor", 0.0);
  // The adaptive barrier update with the probing (Mehrotra) oracle: the default quality-function
  // oracle's golden-section search read the clock hundreds of times per solve (getrusage is a
  // system call) and took 1.6× longer on the published cases.
  opts->SetStringValue("mu_strategy", "adaptive");
  opts->SetStringValue("mu_oracle", "probing");
  if (options.linear_solver == IpoptLinearSolver::kDense) {
    // pivot's dense LDLᵀ through Ipopt's MA27 interface: none of MUMPS' per-call set-up; the
    // workspace is exactly what the analysis asks for.
    register_dense_solver();
    opts->SetStringValue("linear_solver", "ma27");
    opts->SetNumericValue("ma27_la_init_factor", 1.0);
    opts->SetNumericValue("ma27_liw_init_factor", 1.0);
  } else {
    opts->SetStringValue("linear_solver", "mumps");
    // Small systems: MUMPS' default 1000% extra workspace costs more to allocate than to use.
    opts->SetIntegerValue("mumps_mem_percent", 5);
  }
  opts->SetStringValue("nlp_scaling_method", "none");
  // Stop once two iterates in a row are within 10⁻⁶ (newtons, for the force QP): near tol, KKT
  // matrices with barrier terms of 10¹⁸ leave the dual residual at rounding noise, and Ipopt
  // would otherwise spend three more iterations in tiny line-search steps.
  opts->SetIntegerValue("acceptable_iter", 2);
  opts->SetNumericValue("acceptable_tol", 1e-6);
  // No options file: an "ipopt.opt" in the working directory must not change pivot's solves.
  if (impl_->app->Initialize("") != Ipopt::Solve_Succeeded) {
    std::fprintf(stderr, "pivot: Ipopt rejected pivot's options\n");
    std::abort();
  }
  impl_->tnlp = new QpTnlp();
}

IpoptQp::~IpoptQp() {
  // Deleting the application ends its MUMPS instance: also under the lock.
  if (!impl_) return;
  std::unique_lock<std::mutex> lock(ipopt_mutex(), std::defer_lock);
  if (impl_->options.linear_solver == IpoptLinearSolver::kMumps) lock.lock();
  impl_->tnlp = nullptr;
  impl_->app = nullptr;
}
IpoptQp::IpoptQp(IpoptQp&&) noexcept = default;
IpoptQp& IpoptQp::operator=(IpoptQp&&) noexcept = default;

void IpoptQp::solve(const QpProblem& problem, QpResult& result) {
  Impl& s = *impl_;
  QpTnlp& t = *s.tnlp;
  const int n = static_cast<int>(problem.H.rows());
  const int m = static_cast<int>(problem.C.rows());
  // Same dimensions and pattern as the last solve: Ipopt may keep its structures.
  std::vector<int> h_rows, h_cols, c_rows, c_cols;
  pattern_of(problem.H, true, h_rows, h_cols);
  pattern_of(problem.C, false, c_rows, c_cols);
  const bool same = s.solved_once && n == s.last_n && m == s.last_m && h_rows == t.h_rows &&
                    h_cols == t.h_cols && c_rows == t.c_rows && c_cols == t.c_cols;
  t.problem = &problem;
  t.h_rows = std::move(h_rows);
  t.h_cols = std::move(h_cols);
  t.c_rows = std::move(c_rows);
  t.c_cols = std::move(c_cols);
  t.warm = same && s.options.warm_start && t.have_solution;
  s.app->Options()->SetStringValue("warm_start_init_point", t.warm ? "yes" : "no");
  Ipopt::ApplicationReturnStatus status;
  {
    // MUMPS solves take the process-wide lock; dense ones need none (the dense solver keeps its
    // state in Ipopt's arrays, and Ipopt's is per application).
    std::unique_lock<std::mutex> lock(ipopt_mutex(), std::defer_lock);
    if (s.options.linear_solver == IpoptLinearSolver::kMumps) lock.lock();
    status = same ? s.app->ReOptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(&t))
                  : s.app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(&t));
  }
  s.solved_once = true;
  s.last_n = n;
  s.last_m = m;
  t.problem = nullptr;

  result.converged =
      status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  result.status = status_text(status);
  result.iterations = 0;
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = s.app->Statistics(); IsValid(stats))
    result.iterations = stats->IterationCount();
  result.objective = t.objective;
  result.x = t.x;
  result.y = t.y;
  result.z_lower = t.z_lower;
  result.z_upper = t.z_upper;
  result.warm_started = t.warm;
}

}  // namespace pivot::internal
