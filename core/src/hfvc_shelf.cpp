// The shelf front end of HFVC synthesis (hfvc_shelf.hpp).
#include "pivot/hfvc_shelf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "hfvc_force_qp.hpp"
#include "ipopt_qp.hpp"

namespace pivot {
namespace {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using logs::Status;

constexpr double kBalanceTolerance = 1e-3;  // N or N·m

Matrix3d skew(const Vector3d& p) {
  Matrix3d S;
  S << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return S;
}

bool finite_pose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

}  // namespace

namespace {

// Rotation vector of R (axis × angle).
Vector3d rotation_log(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

// Orthonormal basis of the complement of unit vector u (columns), by a Householder QR.
MatrixXd complement_basis(const VectorXd& u) {
  Eigen::HouseholderQR<MatrixXd> qr(u);
  const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(u.size(), u.size());
  return Q.rightCols(u.size() - 1);
}

// The inertia of the primitive about its centre, in O, at uniform density.
Matrix3d primitive_inertia(const ObjectPrimitive& object, double mass) {
  const Vector3d d = object.dimensions;
  if (object.type == PrimitiveType::kCuboid) {
    return (mass / 12.0) * Vector3d(d.y() * d.y() + d.z() * d.z(), d.x() * d.x() + d.z() * d.z(),
                                    d.x() * d.x() + d.y() * d.y())
                               .asDiagonal();
  }
  const double r = 0.5 * d.x(), h = d.z();
  const double lateral = mass * (3 * r * r + h * h) / 12.0;
  return Vector3d(lateral, lateral, 0.5 * mass * r * r).asDiagonal();
}

// The environment contacts' constraints on the object twist V_WO (about p_WO) at X_WO: a
// sticking contact's point does not move (3 rows), a sliding one does not move along its normal
// (1 row), a separating one adds none. Written into the top rows of A (6 columns, at least 3 rows
// per contact); returns their count.
int environment_velocity_rows(const std::vector<EnvironmentContact>& contacts,
                              const Eigen::Isometry3d& X_WO, MatrixXd& A) {
  const Vector3d p_WO = X_WO.translation();
  int rows = 0;
  for (const EnvironmentContact& c : contacts) {
    if (c.mode == ContactMode::kSeparating) continue;
    Eigen::Matrix<double, 3, 6> J;
    J << Matrix3d::Identity(), -skew(contact_position(c, X_WO) - p_WO);
    if (c.mode == ContactMode::kSticking) {
      A.middleRows(rows, 3) = J;
      rows += 3;
    } else {
      A.row(rows++) = c.n_W.transpose() * J;
    }
  }
  return rows;
}

}  // namespace

HfvcSynthesizer::HfvcSynthesizer(HfvcOptions options)
    : options_(options),
      velocity_qp_(
          std::make_unique<internal::IpoptQp>(internal::qp_options(options.linear_solver))),
      force_qp_(std::make_unique<internal::IpoptQp>(internal::qp_options(options.linear_solver))),
      force_workspace_(std::make_unique<internal::ForceQpWorkspace>()) {}
HfvcSynthesizer::~HfvcSynthesizer() = default;
HfvcSynthesizer::HfvcSynthesizer(HfvcSynthesizer&&) noexcept = default;
HfvcSynthesizer& HfvcSynthesizer::operator=(HfvcSynthesizer&&) noexcept = default;

Status HfvcSynthesizer::set_task(const HfvcTask& task) {
  has_task_ = false;
  if (!(task.mass > 0) || !std::isfinite(task.mass))
    return Status::error("HFVC task: object mass must be positive, got " +
                         std::to_string(task.mass));
  if (!task.object.dimensions.allFinite() || !(task.object.dimensions.minCoeff() > 0))
    return Status::error("HFVC task: object dimensions must be positive and finite");
  if (!task.p_OH.allFinite() || !task.n_OH.allFinite())
    return Status::error("HFVC task: the hand contact point and normal must be finite");
  if (std::abs(task.n_OH.norm() - 1.0) > 1e-6)
    return Status::error("HFVC task: the hand contact normal n_OH must be a unit vector");
  if (!finite_pose(task.X_WG)) return Status::error("HFVC task: non-finite subgoal pose");
  if (!(task.hand_patch_half_size >= 0) || !std::isfinite(task.hand_patch_half_size))
    return Status::error("HFVC task: hand_patch_half_size must be non-negative");
  if (!std::isfinite(task.hand_normal_force_per_weight))
    return Status::error("HFVC task: hand_normal_force_per_weight must be finite");
  for (const EnvironmentPlane& p : task.planes)
    if (!p.normal_W.allFinite() || !std::isfinite(p.offset) || !p.centre_W.allFinite() ||
        !p.axis_u_W.allFinite() || !p.axis_v_W.allFinite() || !p.half_size.allFinite() ||
        std::abs(p.normal_W.norm() - 1.0) > 1e-6)
      return Status::error(
          "HFVC task: an environment plane is not finite (or its normal is not a unit vector)");
  for (const EnvironmentContact& c : task.contacts)
    if (!c.p_W.allFinite() || !c.p_O.allFinite() || !c.n_W.allFinite() || !c.slide_W.allFinite() ||
        !(c.mu >= 0) || !std::isfinite(c.mu) || std::abs(c.n_W.norm() - 1.0) > 1e-6)
      return Status::error(
          "HFVC task: an environment contact is not finite (or its normal is not a unit vector)");
  mass_ = task.mass;
  inertia_O_ = primitive_inertia(task.object, task.mass);
  length_ = 0.5 * task.object.dimensions.norm();
  contacts_ = task.contacts;
  p_OH_ = task.p_OH;
  n_OH_ = task.n_OH;
  X_WG_ = task.X_WG;
  patch_ = task.hand_patch_half_size;
  object_ = task.object;
  planes_ = task.planes;
  modes_ = task.modes;
  split_ = task.split;
  task_ = task;
  has_task_ = true;
  return Status::ok();
}

// Step 1: min ‖v_o − v_des‖²_W + ε‖v_h‖² s.t. the mode's velocity constraints, x = [v_o; v_h].
Status HfvcSynthesizer::velocity_step(const Eigen::Isometry3d& X_WO, HfvcStepReport& report) {
  const Vector3d p_WO = X_WO.translation();
  // The desired object twist: straight to the subgoal in unit time.
  report.V_WO_desired.head<3>() = X_WG_.translation() - p_WO;
  report.V_WO_desired.tail<3>() = rotation_log(X_WG_.linear() * X_WO.linear().transpose());
  report.position_error = report.V_WO_desired.head<3>().norm();
  report.rotation_error = report.V_WO_desired.tail<3>().norm();

  // Constraint rows: sticking contacts 3, sliding 1 (normal), the hand's sticking point 3.
  MatrixXd A = MatrixXd::Zero(3 * contacts_.size() + 6, 12);
  MatrixXd E(3 * contacts_.size(), 6);
  int rows = environment_velocity_rows(contacts_, X_WO, E);
  A.topLeftCorner(rows, 6) = E.topRows(rows);
  const Vector3d r_h = X_WO.linear() * p_OH_;
  A.block(rows, 0, 3, 12) << Matrix3d::Identity(), -skew(r_h), -Matrix3d::Identity(),
      Matrix3d::Zero();
  rows += 3;
  if (patch_ > 0) {
    // A sticking patch also turns the hand with the object.
    A.block(rows, 0, 3, 12) << Matrix3d::Zero(), Matrix3d::Identity(), Matrix3d::Zero(),
        -Matrix3d::Identity();
    rows += 3;
  }
  // Independent rows only (redundant contacts would leave Ipopt too few degrees of freedom).
  Eigen::JacobiSVD<MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
  svd.setThreshold(options_.rank_tolerance);
  const int rank = static_cast<int>(svd.rank());
  const MatrixXd V = svd.matrixV();

  VectorXd w(12);
  const double L2 = length_ * length_;
  w << 1, 1, 1, L2, L2, L2, VectorXd::Constant(6, options_.hand_regularisation);
  VectorXd x;
  if (options_.velocity_step_by_ipopt) {
    internal::QpProblem qp;
    qp.resize(12, rank);
    qp.H.diagonal() = 2 * w;
    qp.g.head<6>() = -2 * w.head<6>().cwiseProduct(report.V_WO_desired);
    qp.C = V.leftCols(rank).transpose();
    qp.C = qp.C.unaryExpr([](double v) { return std::abs(v) < 1e-14 ? 0.0 : v; });
    qp.c_lower.setZero();
    qp.c_upper.setZero();
    internal::QpResult result;
    velocity_qp_->solve(qp, result);
    report.iterations += result.iterations;
    if (!result.converged)
      return Status::error("HFVC velocity step: Ipopt did not converge: " + result.status);
    x = result.x;
  } else {
    // x = Z z over the constraints' null space Z; the reduced Hessian is positive definite.
    const MatrixXd Z = V.rightCols(12 - rank);
    VectorXd g = VectorXd::Zero(12);
    g.head<6>() = -w.head<6>().cwiseProduct(report.V_WO_desired);
    const MatrixXd H = Z.transpose() * w.asDiagonal() * Z;
    x = Z * H.ldlt().solve(-Z.transpose() * g);
  }
  report.V_WO = x.head<6>();
  report.V_WH = x.tail<6>();

  // Scale to the speed limits, ramping down near the subgoal.
  const double ramp = std::min(1.0, std::max(report.position_error / options_.slow_distance,
                                             report.rotation_error / options_.slow_angle));
  double s = std::numeric_limits<double>::infinity();
  const double v_lin = report.V_WH.head<3>().norm(), v_ang = report.V_WH.tail<3>().norm();
  if (v_lin > 1e-12) s = std::min(s, options_.max_hand_speed / v_lin);
  if (v_ang > 1e-12) s = std::min(s, options_.max_hand_angular_speed / v_ang);
  report.scale = std::isfinite(s) ? s * ramp : 0.0;
  report.V_WO *= report.scale;
  report.V_WH *= report.scale;
  return Status::ok();
}

// Step 3: min Σ‖λ_i − f_des n_i‖² + ‖λ_h‖² + w‖α‖² under friction pyramids, the object's
// quasi-dynamic balance with acceleration Σ α_k d_k, and the hand's normal-force floor
// (hfvc_force_qp.hpp).
Status HfvcSynthesizer::force_step(const Eigen::Isometry3d& X_WO, HfvcStepReport& report) {
  const Vector3d p_WO = X_WO.translation();
  const Matrix3d R = X_WO.linear();
  internal::ForceQpInput& in = force_workspace_->input;
  in.environment.clear();
  in.hand_r_W.clear();
  in.generators.clear();
  for (const EnvironmentContact& c : contacts_) {
    if (c.mode == ContactMode::kSeparating) continue;
    internal::ForceQpContact q;
    q.r_W = contact_position(c, X_WO) - p_WO;
    q.n_W = c.n_W;
    q.mu = c.mu;
    q.sliding = c.mode == ContactMode::kSliding;
    if (q.sliding) {
      // The slip direction under the chosen twist, or the planned one when it barely moves.
      Vector3d slip = report.V_WO.head<3>() + report.V_WO.tail<3>().cross(q.r_W);
      slip -= c.n_W * c.n_W.dot(slip);
      q.slip_W = slip.norm() > 1e-6 ? slip.normalized() : c.slide_W;
    }
    in.environment.push_back(q);
  }
  // Acceleration generators: a cone around the object's twist, in the metric that weighs
  // rotation by the object's size.
  Vector6d scale;
  scale << 1, 1, 1, length_, length_, length_;
  const Vector6d y = report.V_WO.cwiseProduct(scale);
  if (y.norm() > 1e-9) {
    const Vector6d u = y.normalized();
    const MatrixXd B = complement_basis(u);
    in.generators.push_back(u.cwiseQuotient(scale));
    const double t = std::tan(options_.acceleration_cone);
    for (int j = 0; j < 5; ++j)
      for (double sign : {1.0, -1.0})
        in.generators.push_back((u + sign * t * B.col(j)).normalized().cwiseQuotient(scale));
  }
  // The hand's contact points: the point itself, or the patch's four corners.
  const Vector3d r_h = R * p_OH_;
  in.hand_n_W = R * n_OH_;
  if (patch_ > 0) {
    const Eigen::Matrix<double, 3, 2> T = complement_basis(in.hand_n_W);
    for (double a : {-patch_, patch_})
      for (double b : {-patch_, patch_}) in.hand_r_W.push_back(r_h + a * T.col(0) + b * T.col(1));
  } else {
    in.hand_r_W.push_back(r_h);
  }
  in.mass = mass_;
  in.inertia_W = R * inertia_O_ * R.transpose();
  in.gravity = options_.gravity;
  in.pyramid_sides = options_.pyramid_sides;
  in.hand_friction = options_.hand_friction * (1.0 - options_.hand_friction_margin);
  in.min_hand_normal_force = hand_normal_force_floor();
  in.desired_normal_force = options_.desired_normal_force;
  in.max_acceleration = options_.max_acceleration;

  internal::QpProblem& qp = force_workspace_->problem;
  const internal::ForceQpLayout L = internal::build_force_qp(in, qp);
  internal::QpResult result;
  force_qp_->solve(qp, result);
  report.iterations += result.iterations;
  report.solver_status = result.status;
  if (result.x.size() == L.variables) {
    report.lambda = result.x.head(L.generator_column);
    report.kkt_stationarity = internal::qp_stationarity(qp, result);
    report.max_violation = internal::qp_violation(qp, result.x);
    // The hand's wrench about its contact point.
    Vector6d& w = report.hand_wrench;
    for (int j = 0; j < L.hand_points; ++j) {
      const Vector3d f = result.x.segment<3>(L.hand_column + 3 * j);
      w.head<3>() += f;
      w.tail<3>() += (in.hand_r_W[j] - r_h).cross(f);
    }
  }
  if (!result.converged) return Status::error("HFVC force QP: " + result.status);
  const double residual = result.x.tail(6).cwiseAbs().maxCoeff();
  const double weight = mass_ * options_.gravity;
  if (weight > 0)
    report.balance_residual = std::max(result.x.tail(6).head<3>().cwiseAbs().maxCoeff() / weight,
                                       result.x.tail(3).cwiseAbs().maxCoeff() / (weight * length_));
  if (residual > kBalanceTolerance) {
    report.solver_status = "infeasible: no contact forces balance the object (residual " +
                           std::to_string(residual) + ")";
    return Status::error("HFVC force QP " + report.solver_status);
  }
  return Status::ok();
}

// Step 2, maximum velocity control: the force direction closest to the contact normal and
// orthogonal to the velocity. It is a pure force (no torque): the normal with its component along
// the hand's linear velocity removed, which is then orthogonal to the whole twist whatever its
// rotation (and keeps metres and radians from being compared).
int HfvcSynthesizer::maximal_split(const Eigen::Isometry3d& X_WO, const HfvcStepReport& report,
                                   Matrix6d& T) const {
  Vector6d t = Vector6d::Zero();
  t.head<3>() = X_WO.linear() * n_OH_;
  const double speed = report.V_WH.head<3>().norm();
  if (speed > 1e-12) {
    const Vector3d v = report.V_WH.head<3>() / speed;
    t.head<3>() -= t.head<3>().dot(v) * v;
  }
  T.setIdentity();
  if (t.norm() < options_.parallel_tolerance) return 6;  // pushing along the normal
  const Vector6d f = t.normalized();
  T.topRows<5>() = complement_basis(f).transpose();
  T.row(5) = f.transpose();
  return 5;
}

// Step 2, Hou & Mason's split: the hand twists of the object's free motions (the null space of
// the environment contacts' velocity rows) are velocity-controlled, their complement is not.
int HfvcSynthesizer::minimal_split(const Eigen::Isometry3d& X_WO, Matrix6d& T) const {
  MatrixXd A(3 * contacts_.size(), 6);
  const int rows = environment_velocity_rows(contacts_, X_WO, A);
  MatrixXd U = Matrix6d::Identity();  // the object's free motions
  if (rows > 0) {
    Eigen::JacobiSVD<MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
    svd.setThreshold(options_.rank_tolerance);
    U = svd.matrixV().rightCols(6 - svd.rank());
  }
  const int n_v = static_cast<int>(U.cols());
  if (n_v == 0) {
    T.setIdentity();
    return 0;
  }
  // Their hand twists about the contact point, J_h U with J_h = [I −[r_h]×; 0 I].
  Matrix6d J_h = Matrix6d::Identity();
  J_h.topRightCorner<3, 3>() = -skew(X_WO.linear() * p_OH_);
  const MatrixXd M = J_h * U;
  Eigen::HouseholderQR<MatrixXd> qr(M);
  const Matrix6d Q = qr.householderQ() * Matrix6d::Identity();
  T = Q.transpose();
  return n_v;
}

Status HfvcSynthesizer::synthesize(const Eigen::Isometry3d& X_WO, HfvcCommand& command,
                                   HfvcStepReport& report) {
  report = HfvcStepReport{};
  if (!has_task_) return Status::error("HFVC: synthesize() before set_task()");
  if (!finite_pose(X_WO)) return Status::error("HFVC: non-finite object pose");
  if (!planes_.empty())
    PIVOT_RETURN_IF_ERROR(
        find_environment_contacts(object_, X_WO, X_WG_, planes_, modes_, contacts_));
  if (Status v = velocity_step(X_WO, report); !v.is_ok()) {
    command = HfvcCommand{};  // hold still
    return v;
  }

  // Step 2: the split.
  command = HfvcCommand{};
  const int n_v = split_ == HfvcSplit::kMinimal ? minimal_split(X_WO, command.T)
                                                : maximal_split(X_WO, report, command.T);
  command.n_velocity = n_v;
  command.eta = command.T * report.V_WH;  // the force part is replaced below
  if (n_v == 6) return Status::ok();
  report.n_force = 6 - n_v;

  // Step 3: the force magnitudes. When no force balances the object the least-violating one is
  // commanded (and the step reported failed); when Ipopt fails, pure velocity control.
  const Status force = force_step(X_WO, report);
  const bool infeasible = !force.is_ok() && report.solver_status.rfind("infeasible:", 0) == 0;
  if (!force.is_ok() && !infeasible) {
    command.n_velocity = 6;
    command.T.setIdentity();
    command.eta = report.V_WH;
    report.n_force = 0;
    return force;
  }
  command.eta.tail(6 - n_v) = command.T.bottomRows(6 - n_v) * report.hand_wrench;
  if (n_v == 5) {
    report.force_direction = command.T.row(5).transpose();
    report.force_magnitude = command.eta(5);
  } else {
    const Vector6d w = command.desired_wrench();
    report.force_magnitude = w.norm();
    if (report.force_magnitude > 0) report.force_direction = w / report.force_magnitude;
  }
  report.force_infeasible = infeasible;
  return force;
}

double HfvcSynthesizer::hand_normal_force_floor() const {
  const double per_weight = task_.hand_normal_force_per_weight >= 0
                                ? task_.hand_normal_force_per_weight
                                : options_.hand_normal_force_per_weight;
  return std::max(options_.min_hand_normal_force, per_weight * mass_ * options_.gravity);
}

const char* hfvc_split_name(HfvcSplit split) {
  return split == HfvcSplit::kMinimal ? "minimal" : "maximal";
}

}  // namespace pivot
