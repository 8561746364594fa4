// The force QP's verdict against a second solver on recorded steps of sampled skill executions.
//
// Every control step of a few sampled scenes' executions is recorded (the pose the synthesis saw,
// the contacts it used, the object twist it chose) and its force problem is posed again here, from
// the physics, as a problem whose feasible set lies inside pivot's: circular friction cones of
// radius μ·cos(π/P) (inside pivot's P-sided pyramids inscribed in the cone of μ), sliding forces on
// the cone's edge against the slip, the hand's patch as four points on the circle inscribed in its
// square, the hand's normal-force floor, and an acceleration along the chosen object twist only
// (one of pivot's acceleration generators, with the same bound). It is
// solved by Ipopt with MUMPS as a smooth convex program (a cone as μ'λ_n − sqrt(|λ_t|² + ε²) ≥ 0)
// minimising the balance residual. A step this problem balances to 10⁻⁵ N must not be one that
// pivot's force QP calls infeasible.
#include <gtest/gtest.h>

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "pivot/hfvc_execution.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/scene.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::VectorXd;

// One recorded force problem, in physical terms.
struct ForceCase {
  struct Point {
    Vector3d r;  // from the object's centre (W)
    Vector3d n;  // into the object
    double mu = 0;
    bool sliding = false;
    Vector3d slip = Vector3d::Zero();
  };
  std::vector<Point> points;  // environment contacts, then the hand's
  int hand_first = 0;
  Vector3d hand_n = Vector3d::UnitX();
  double hand_floor = 0;  // N
  double mass = 0;
  Matrix3d inertia = Matrix3d::Zero();
  Vector6d acceleration = Vector6d::Zero();  // per unit weight, the direction allowed
  double max_weight = 0;
  bool pivot_infeasible = false;
};

Matrix3d cross_matrix(const Vector3d& p) {
  Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

// Orthonormal tangents of n.
std::pair<Vector3d, Vector3d> tangents_of(const Vector3d& n) {
  const Vector3d a = std::abs(n.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  const Vector3d t1 = (a - a.dot(n) * n).normalized();
  return {t1, n.cross(t1)};
}

// Variables: 3 per point (forces in W), the acceleration weight, 6 balance slacks.
// Constraints: 6 balance rows; per point that is not sliding a smooth cone row and a normal row;
// per sliding point 2 edge rows and a normal row; the hand's normal floor.
class FeasibilityNlp : public Ipopt::TNLP {
 public:
  explicit FeasibilityNlp(const ForceCase& c) : c_(c) {
    n_ = 3 * static_cast<int>(c.points.size()) + 1 + 6;
    m_ = 6 + 1;
    for (const auto& p : c.points) m_ += p.sliding ? 3 : 2;
  }
  double residual = std::numeric_limits<double>::infinity();

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = n_;
    m = m_;
    nnz_jac = n_ * m_;  // dense: small problems
    nnz_h = n_ * (n_ + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) x_l[i] = -1e20, x_u[i] = 1e20;
    x_l[n - 7] = 0.0;
    x_u[n - 7] = c_.max_weight;
    for (int i = 0; i < m; ++i) g_l[i] = 0.0, g_u[i] = 1e20;
    // Balance: Σλ − m a α + s = −m g (forces), Σ r×λ − I ω̇ α + s = 0.
    for (int i = 0; i < 6; ++i) g_l[i] = g_u[i] = 0.0;
    g_l[2] = g_u[2] = c_.mass * 9.81;
    int row = 6;
    for (const auto& p : c_.points) {
      if (p.sliding) g_u[row] = g_u[row + 1] = 0.0;  // the edge rows are equalities
      row += p.sliding ? 3 : 2;
    }
    g_l[m - 1] = c_.hand_floor;
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) x[i] = 0.0;
    for (std::size_t k = 0; k < c_.points.size(); ++k)
      for (int j = 0; j < 3; ++j) x[3 * k + j] = 0.5 * c_.points[k].n[j];
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    f = 0;
    for (int i = n - 6; i < n; ++i) f += 0.5 * 1e4 * x[i] * x[i];
    for (int i = 0; i < n - 7; ++i) f += 0.5 * 1e-6 * x[i] * x[i];
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    for (int i = 0; i < n; ++i) g[i] = 0.0;
    for (int i = n - 6; i < n; ++i) g[i] = 1e4 * x[i];
    for (int i = 0; i < n - 7; ++i) g[i] = 1e-6 * x[i];
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m,
              Ipopt::Number* g) override {
    VectorXd J(n * m);
    jacobian(x, J.data());
    // The linear rows are J x; the cone rows are computed exactly.
    int row = 0;
    for (; row < 6; ++row) g[row] = dot_row(J, row, x, n);
    for (std::size_t k = 0; k < c_.points.size(); ++k) {
      const auto& p = c_.points[k];
      const Vector3d l(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      if (p.sliding) {
        g[row] = dot_row(J, row, x, n);
        g[row + 1] = dot_row(J, row + 1, x, n);
        g[row + 2] = dot_row(J, row + 2, x, n);
        row += 3;
      } else {
        const double ln = l.dot(p.n);
        const Vector3d lt = l - ln * p.n;
        g[row] = cone_mu(p) * ln - std::sqrt(lt.squaredNorm() + kEps * kEps);
        g[row + 1] = ln;
        row += 2;
      }
    }
    g[row] = dot_row(J, row, x, n);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int r = 0; r < m; ++r)
        for (int j = 0; j < n; ++j) iRow[r * n + j] = r, jCol[r * n + j] = j;
      return true;
    }
    jacobian(x, values);
    return true;
  }
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      int k = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) iRow[k] = i, jCol[k] = j, ++k;
      return true;
    }
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int i = n - 6; i < n; ++i) H(i, i) = obj_factor * 1e4;
    for (int i = 0; i < n - 7; ++i) H(i, i) = obj_factor * 1e-6;
    int row = 6;
    for (std::size_t k = 0; k < c_.points.size(); ++k) {
      const auto& p = c_.points[k];
      if (p.sliding) {
        row += 3;
        continue;
      }
      // −sqrt(|P λ|² + ε²), P = I − n nᵀ: Hessian −(P/s − P λ λᵀ P / s³).
      const Vector3d l(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      const Matrix3d P = Matrix3d::Identity() - p.n * p.n.transpose();
      const Vector3d u = P * l;
      const double s = std::sqrt(u.squaredNorm() + kEps * kEps);
      const Matrix3d h = -(P / s - u * u.transpose() / (s * s * s));
      H.block<3, 3>(3 * k, 3 * k) += lambda[row] * h;
      row += 2;
    }
    int k = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= i; ++j) values[k++] = H(i, j);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    residual = 0;
    for (int i = n - 6; i < n; ++i) residual = std::max(residual, std::abs(x[i]));
    // A point that breaks a cone or the floor by more than the tolerance does not count.
    for (std::size_t k = 0; k < c_.points.size(); ++k) {
      const auto& p = c_.points[k];
      const Vector3d l(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
      const double ln = l.dot(p.n);
      const Vector3d lt = l - ln * p.n;
      const double violation =
          p.sliding ? (lt + p.mu * ln * p.slip).norm() : lt.norm() - cone_mu(p) * ln;
      if (violation > 1e-6 || ln < -1e-6) residual = std::numeric_limits<double>::infinity();
    }
  }

 private:
  static constexpr double kEps = 1e-9;
  double cone_mu(const ForceCase::Point& p) const { return p.mu * std::cos(M_PI / 8); }
  static double dot_row(const VectorXd& J, int row, const Ipopt::Number* x, int n) {
    double s = 0;
    for (int j = 0; j < n; ++j) s += J[row * n + j] * x[j];
    return s;
  }
  // The dense Jacobian, row-major.
  void jacobian(const Ipopt::Number* x, double* J) const {
    const int n = n_;
    std::fill(J, J + n * m_, 0.0);
    auto at = [&](int r, int c) -> double& { return J[r * n + c]; };
    for (std::size_t k = 0; k < c_.points.size(); ++k) {
      const Matrix3d S = cross_matrix(c_.points[k].r);
      for (int i = 0; i < 3; ++i) {
        at(i, 3 * k + i) = 1.0;
        for (int j = 0; j < 3; ++j) at(3 + i, 3 * k + j) = S(i, j);
      }
    }
    for (int i = 0; i < 3; ++i) {
      at(i, n - 7) = -c_.mass * c_.acceleration[i];
      at(3 + i, n - 7) = -(c_.inertia * c_.acceleration.tail<3>())[i];
    }
    for (int i = 0; i < 6; ++i) at(i, n - 6 + i) = 1.0;
    int row = 6;
    for (std::size_t k = 0; k < c_.points.size(); ++k) {
      const auto& p = c_.points[k];
      if (p.sliding) {
        // λ_t + μ λ_n s = 0 along both tangents, and λ_n ≥ 0.
        const auto [t1, t2] = tangents_of(p.n);
        const Vector3d rows[2] = {t1 + p.mu * t1.dot(p.slip) * p.n,
                                  t2 + p.mu * t2.dot(p.slip) * p.n};
        for (int r = 0; r < 2; ++r)
          for (int j = 0; j < 3; ++j) at(row + r, 3 * k + j) = rows[r][j];
        for (int j = 0; j < 3; ++j) at(row + 2, 3 * k + j) = p.n[j];
        row += 3;
      } else {
        const Vector3d l(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
        const Matrix3d P = Matrix3d::Identity() - p.n * p.n.transpose();
        const Vector3d u = P * l;
        const Vector3d grad = cone_mu(p) * p.n - u / std::sqrt(u.squaredNorm() + kEps * kEps);
        for (int j = 0; j < 3; ++j) at(row, 3 * k + j) = grad[j];
        for (int j = 0; j < 3; ++j) at(row + 1, 3 * k + j) = p.n[j];
        row += 2;
      }
    }
    for (std::size_t k = c_.hand_first; k < c_.points.size(); ++k)
      for (int j = 0; j < 3; ++j) at(row, 3 * k + j) = c_.hand_n[j];
  }

  const ForceCase& c_;
  int n_ = 0, m_ = 0;
};

// The balance residual (N or N·m) the second solver reaches, infinity if it fails.
double independent_residual(const ForceCase& c) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("linear_solver", "mumps");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-10);
  app->Options()->SetIntegerValue("max_iter", 500);
  if (app->Initialize() != Ipopt::Solve_Succeeded) return std::numeric_limits<double>::infinity();
  Ipopt::SmartPtr<FeasibilityNlp> nlp = new FeasibilityNlp(c);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  if (status != Ipopt::Solve_Succeeded && status != Ipopt::Solved_To_Acceptable_Level)
    return std::numeric_limits<double>::infinity();
  return nlp->residual;
}

// The force case of one synthesis step, from what the synthesizer saw and decided.
ForceCase record(const HfvcSynthesizer& synthesizer, const Eigen::Isometry3d& X_WO,
                 const HfvcStepReport& report) {
  const HfvcTask& task = synthesizer.task();
  const HfvcOptions& o = synthesizer.options();
  ForceCase c;
  const Vector3d p_WO = X_WO.translation();
  for (const EnvironmentContact& e : synthesizer.contacts()) {
    if (e.mode == ContactMode::kSeparating) continue;
    ForceCase::Point p;
    p.r = contact_position(e, X_WO) - p_WO;
    p.n = e.n_W;
    p.mu = e.mu;
    p.sliding = e.mode == ContactMode::kSliding;
    if (p.sliding) {
      Vector3d slip = report.V_WO.head<3>() + report.V_WO.tail<3>().cross(p.r);
      slip -= e.n_W * e.n_W.dot(slip);
      p.slip = slip.norm() > 1e-6 ? slip.normalized() : e.slide_W;
    }
    c.points.push_back(p);
  }
  c.hand_first = static_cast<int>(c.points.size());
  const Matrix3d R = X_WO.linear();
  c.hand_n = R * task.n_OH;
  const Vector3d r_h = R * task.p_OH;
  // The patch: four points on the circle inscribed in pivot's square of corners, whatever its
  // turn about the normal (a force anywhere in the square is a blend of corner forces, each in
  // its pyramid when the force is in the cone); a point hand: the point.
  const auto [t1, t2] = tangents_of(c.hand_n);
  const double a = task.hand_patch_half_size;
  std::vector<Vector3d> hand{r_h};
  if (a > 0) hand = {r_h + a * t1, r_h - a * t1, r_h + a * t2, r_h - a * t2};
  for (const Vector3d& q : hand) {
    ForceCase::Point h;
    h.r = q;
    h.n = c.hand_n;
    h.mu = o.hand_friction * (1.0 - o.hand_friction_margin);
    c.points.push_back(h);
  }
  c.hand_floor = synthesizer.hand_normal_force_floor();
  c.mass = task.mass;
  const Vector3d d = task.object.dimensions;
  if (task.object.type == PrimitiveType::kCuboid) {
    c.inertia =
        (task.mass / 12.0) * Vector3d(d.y() * d.y() + d.z() * d.z(), d.x() * d.x() + d.z() * d.z(),
                                      d.x() * d.x() + d.y() * d.y())
                                 .asDiagonal();
  } else {
    const double r = 0.5 * d.x(), lateral = task.mass * (3 * r * r + d.z() * d.z()) / 12.0;
    c.inertia = Vector3d(lateral, lateral, 0.5 * task.mass * r * r).asDiagonal();
  }
  c.inertia = R * c.inertia * R.transpose();
  // The acceleration along the chosen twist, unit length in the metric weighing rotation by the
  // object's half diagonal (pivot's first generator).
  const double L = 0.5 * d.norm();
  Vector6d scale;
  scale << 1, 1, 1, L, L, L;
  const Vector6d y = report.V_WO.cwiseProduct(scale);
  c.acceleration =
      y.norm() > 1e-9 ? Vector6d(y.normalized().cwiseQuotient(scale)) : Vector6d::Zero();
  c.max_weight = o.max_acceleration;
  c.pivot_infeasible = report.force_infeasible;
  return c;
}

TEST(SkillForceFeasibility, NoStepPivotCallsInfeasibleIsBalancedByASecondSolver) {
  std::vector<ForceCase> cases;
  for (std::uint64_t seed = 1; seed <= 24 && cases.size() < 400; ++seed) {
    Scene scene;
    ASSERT_TRUE(sample_scene(seed, {}, scene).is_ok());
    scene.robot.urdf.clear();
    const ObjectPrimitive object = true_primitive(scene.objects[0]);
    const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
    std::vector<HfvcParameter> parameters;
    if (!generate_parameters(object, planes, {}, parameters).is_ok()) continue;
    std::mt19937_64 rng(seed);
    std::shuffle(parameters.begin(), parameters.end(), rng);
    HfvcSynthesizer synthesizer;
    int executed = 0;
    for (std::size_t k = 0; k < parameters.size() && executed < 3; ++k) {
      std::unique_ptr<SimSkillRobot> robot;
      ASSERT_TRUE(SimSkillRobot::create(scene, {}, robot).is_ok());
      ExecutionTask task{object, planes, parameters[k], scene.objects[0].mass};
      ExecutionOptions options;
      options.time_limit = 1.5;
      int step = 0;
      const ExecutionObserver watch = [&](const ExecutionStep& s) {
        // Every fourth force step, to spread the sample over executions.
        if (s.report == nullptr || s.report->n_force == 0 || step++ % 4 != 0) return;
        cases.push_back(record(synthesizer, s.observation->X_WO, *s.report));
      };
      ExecutionResult result;
      ASSERT_TRUE(execute_hfvc(task, *robot, options, synthesizer, result, watch).is_ok());
      if (result.end != ExecutionEnd::kRejected) ++executed;
    }
  }
  int pivot_infeasible = 0, independent_feasible = 0, disagreements = 0;
  for (const ForceCase& c : cases) {
    const double residual = independent_residual(c);
    const bool feasible = residual < 1e-5;
    pivot_infeasible += c.pivot_infeasible;
    independent_feasible += feasible;
    if (feasible && c.pivot_infeasible) ++disagreements;
  }
  std::printf("%zu steps: pivot infeasible %d, the second solver balances %d, disagreements %d\n",
              cases.size(), pivot_infeasible, independent_feasible, disagreements);
  // The sample must hold both verdicts, or it tests nothing.
  EXPECT_GE(cases.size(), 200u);
  EXPECT_GE(pivot_infeasible, 20);
  EXPECT_GE(independent_feasible, 20);
  EXPECT_EQ(disagreements, 0);
}

}  // namespace
}  // namespace pivot::sim
