// The contact engine's time step: the fingertip's execution law, contact detection, the block
// Gauss-Seidel solve of the convex contact problem, integration, and the arm following by IK.
#include <algorithm>
#include <cmath>

#include "physics_internal.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Small products written out (the generic ones are not inlined).
Vector3d mul(const Matrix3d& A, const Vector3d& x) {
  return {A(0, 0) * x[0] + A(0, 1) * x[1] + A(0, 2) * x[2],
          A(1, 0) * x[0] + A(1, 1) * x[1] + A(1, 2) * x[2],
          A(2, 0) * x[0] + A(2, 1) * x[1] + A(2, 2) * x[2]};
}
Vector3d mul(const Eigen::Matrix<double, 3, 6>& J, const Vector6d& v) {
  Vector3d u;
  for (int i = 0; i < 3; ++i) {
    double s = 0.0;
    for (int k = 0; k < 6; ++k) s += J(i, k) * v[k];
    u[i] = s;
  }
  return u;
}
// v += sign · M x.
void add_mul(Vector6d& v, const Eigen::Matrix<double, 6, 3>& M, const Vector3d& x, double sign) {
  const Vector3d y = sign * x;
  for (int k = 0; k < 6; ++k) v[k] += M(k, 0) * y[0] + M(k, 1) * y[1] + M(k, 2) * y[2];
}

Matrix3d skew(const Vector3d& r) {
  Matrix3d S;
  S << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return S;
}

// Pose error of the reference from the current pose, [p_ref − p; log(R_ref Rᵀ)], clamped to the
// drive's limits.
Vector6d reference_error(const PhysicsData& d, int f, const DriveGains& g) {
  Vector6d e;
  e.head<3>() = d.X_WRef.translation() - d.X_WB[f].translation();
  e.tail<3>() = rotation_log(d.X_WRef.linear() * d.X_WB[f].linear().transpose());
  const double p = e.head<3>().norm(), r = e.tail<3>().norm();
  if (p > g.max_position_error) e.head<3>() *= g.max_position_error / p;
  if (r > g.max_rotation_error) e.tail<3>() *= g.max_rotation_error / r;
  return e;
}

// The fingertip's execution law as an implicit wrench w = w0 − K v over a step of h.
void drive(const PhysicsModel& model, PhysicsData& d, double h, Vector6d& w0, Matrix6d& K) {
  const int f = model.fingertip();
  const DriveGains& g = model.fingertip_spec().gains;
  const int nv = d.command.n_velocity;
  const auto Tv = d.command.T.topRows(nv);
  const auto Tf = d.command.T.bottomRows(6 - nv);
  const Vector6d ve = Tv.transpose() * d.command.eta.head(nv);
  const Vector6d fe = Tf.transpose() * d.command.eta.tail(6 - nv);
  // The reference moves at the commanded velocity.
  d.X_WRef.translation() += h * ve.head<3>();
  d.X_WRef.linear() = internal::rotation_exp(h * ve.tail<3>()) * d.X_WRef.linear();
  const Matrix6d Pv = Tv.transpose() * Tv;
  const Vector6d e = Pv * reference_error(d, f, g);
  const Vector6d s = g.Sv.cwiseSqrt();
  w0 = g.Sv.cwiseProduct(e) + g.Sf.cwiseProduct(fe);
  K = h * (s.asDiagonal() * Pv * s.asDiagonal());
  K.diagonal() += g.D;
}

// A pad's impedance law as an implicit wrench w0 − K v over a step of h, in world axes: per axis
// of its reference, the stiffness term clamped to the axis' force limit (a clamped axis keeps
// only its damping implicit).
void pad_drive(const PhysicsModel& model, const PhysicsData& d, int body, double h, Vector6d& w0,
               Matrix6d& K) {
  const int p = model.bodies()[body].pad;
  const PadSpec& spec = model.pad_specs()[p];
  const PhysicsData::PadDrive& pad = d.pads[p];
  const Matrix3d R = pad.X_WRef.linear();
  Vector6d e;
  e.head<3>() = R.transpose() * (pad.X_WRef.translation() - d.X_WB[body].translation());
  e.tail<3>() = R.transpose() * rotation_log(R * d.X_WB[body].linear().transpose());
  Vector6d w_local, k_local;
  for (int i = 0; i < 6; ++i) {
    const double f = spec.stiffness[i] * e[i], limit = pad.force_limit[i];
    const bool clamped = std::abs(f) > limit;
    w_local[i] = clamped ? std::copysign(limit, f) : f;
    k_local[i] = (clamped ? 0.0 : h * spec.stiffness[i]) + spec.damping[i];
  }
  Matrix6d Rb = Matrix6d::Zero();
  Rb.topLeftCorner<3, 3>() = R;
  Rb.bottomRightCorner<3, 3>() = R;
  w0 = Rb * w_local;
  K = Rb * k_local.asDiagonal() * Rb.transpose();
}

// Per body: the inverse of the step's matrix H and the velocity without contacts, H⁻¹ g.
void free_motion(const PhysicsModel& model, PhysicsData& d, double h, Vector6d& w0, Matrix6d& K) {
  const auto& opt = model.options();
  const double carry = opt.inertia ? 1.0 : 0.0;
  for (std::size_t b = 0; b < model.bodies().size(); ++b) {
    const RigidBody& body = model.bodies()[b];
    const Matrix3d R = d.X_WB[b].linear();
    const Matrix3d I_W = R * body.inertia_B * R.transpose();
    if (body.pad >= 0) {
      Vector6d pw0;
      Matrix6d pK;
      pad_drive(model, d, static_cast<int>(b), h, pw0, pK);
      Matrix6d H = pK;
      H.topLeftCorner<3, 3>() += Matrix3d::Identity() * (body.mass / h);
      H.bottomRightCorner<3, 3>() += I_W / h;
      Vector6d g = pw0 + d.external_wrench_W[b];
      g.head<3>() += body.mass / h * carry * d.V_WB[b].head<3>();
      g.tail<3>() += I_W / h * carry * d.V_WB[b].tail<3>();
      d.H_inv[b] = H.inverse();
      d.v[b] = d.H_inv[b] * g;
      continue;
    }
    if (body.driven) {
      drive(model, d, h, w0, K);
      Matrix6d H = K;
      H.topLeftCorner<3, 3>() += Matrix3d::Identity() * (body.mass / h);
      H.bottomRightCorner<3, 3>() += I_W / h;
      Vector6d g = w0 + d.external_wrench_W[b];
      g.head<3>() += body.mass / h * carry * d.V_WB[b].head<3>();
      g.tail<3>() += I_W / h * carry * d.V_WB[b].tail<3>();
      d.H_inv[b] = H.inverse();
      d.v[b] = d.H_inv[b] * g;
      continue;
    }
    const Matrix3d I_W_inv = R * body.inertia_B.inverse() * R.transpose();
    d.H_inv[b].setZero();
    d.H_inv[b].topLeftCorner<3, 3>() = Matrix3d::Identity() * (h / body.mass);
    d.H_inv[b].bottomRightCorner<3, 3>() = I_W_inv * h;
    const Vector6d& F = d.external_wrench_W[b];
    d.v[b].head<3>() = carry * d.V_WB[b].head<3>() + h * (opt.gravity + F.head<3>() / body.mass);
    // Gyroscopic terms are left out (short contact-dominated motions; see docs/sim.md).
    d.v[b].tail<3>() = carry * d.V_WB[b].tail<3>() + h * (I_W_inv * F.tail<3>());
  }
}

Eigen::Isometry3d geometry_pose(const PhysicsModel& model, const PhysicsData& d, int g) {
  const Geometry& geom = model.geometries()[g];
  return geom.body < 0 ? geom.X_BG : d.X_WB[geom.body] * geom.X_BG;
}

// True when a moving geometry's bounding sphere is farther than the margin from a static box.
bool far_from_static(const Geometry& fixed, const Geometry& moving, const PhysicsData& d,
                     double margin) {
  if (fixed.shape.type != ShapeType::kHull || fixed.shape.hull.vertices.size() != 8) return false;
  const Eigen::Isometry3d X_WG = d.X_WB[moving.body] * moving.X_BG;
  const Vector3d c = fixed.X_BG.inverse() * X_WG.translation();
  const Vector3d outside = (c.cwiseAbs() - fixed.size / 2).cwiseMax(0.0);
  return outside.norm() > moving.shape.bounding_radius() + margin;
}

// Contacts of every pair of geometries that can move relative to each other, with forces
// warm-started from the last step's contact at the same place.
void detect(const PhysicsModel& model, PhysicsData& d) {
  d.previous.swap(d.contacts);
  d.contacts.clear();
  const auto& geoms = model.geometries();
  const double margin = model.options().contact_margin;
  for (std::size_t i = 0; i < geoms.size(); ++i) {
    for (std::size_t j = i + 1; j < geoms.size(); ++j) {
      if (geoms[i].body < 0 && geoms[j].body < 0) continue;
      if (geoms[i].body == geoms[j].body) continue;
      if (geoms[i].body < 0 && far_from_static(geoms[i], geoms[j], d, margin)) continue;
      d.points.clear();
      collide(geoms[i].shape, geometry_pose(model, d, static_cast<int>(i)), geoms[j].shape,
              geometry_pose(model, d, static_cast<int>(j)), margin, d.points);
      if (d.points.empty()) continue;
      const double mu = model.friction(static_cast<int>(i), static_cast<int>(j));
      // The points of a face manifold share their normal: one tangent basis for all of them.
      Vector3d n = d.points.front().n_W, t1, t2;
      internal::tangent_basis(n, t1, t2);
      for (const ContactPoint& p : d.points) {
        Contact c;
        c.geometry_a = static_cast<int>(i), c.geometry_b = static_cast<int>(j);
        c.body_a = geoms[i].body, c.body_b = geoms[j].body;
        c.p_W = p.p_W, c.n_W = p.n_W, c.gap = p.gap, c.feature = p.feature;
        if (p.n_W != n) n = p.n_W, internal::tangent_basis(n, t1, t2);
        c.t1_W = t1, c.t2_W = t2;
        c.mu = mu;
        // Warm start from the nearest previous contact of the pair within 2 mm.
        double best = 0.002 * 0.002;
        for (const Contact& q : d.previous) {
          if (q.geometry_a != c.geometry_a || q.geometry_b != c.geometry_b) continue;
          const double dist = (q.p_W - c.p_W).squaredNorm();
          if (dist < best) {
            best = dist;
            const Vector3d f = q.force_W();
            c.force = Vector3d(c.n_W.dot(f), c.t1_W.dot(f), c.t2_W.dot(f));
          }
        }
        if (c.force.x() < 0 || std::sqrt(c.force.y() * c.force.y() + c.force.z() * c.force.z()) >
                                   c.mu * c.force.x() * 1.0001)
          c.force.setZero();
        d.contacts.push_back(c);
      }
    }
  }
}

// Jacobians, Delassus blocks and biases of every contact; the warm-start forces applied to v.
void build_rows(const PhysicsModel& model, PhysicsData& d, double h) {
  d.rows.resize(d.contacts.size());
  for (std::size_t i = 0; i < d.contacts.size(); ++i) {
    const Contact& c = d.contacts[i];
    PhysicsData::Row& r = d.rows[i];
    Matrix3d C;
    C.col(0) = c.n_W, C.col(1) = c.t1_W, C.col(2) = c.t2_W;
    r.slot_a = c.body_a, r.slot_b = c.body_b;
    r.W.setZero();
    const auto side = [&](int body, Eigen::Matrix<double, 3, 6>& J,
                          Eigen::Matrix<double, 6, 3>& M) {
      if (body < 0) return;
      J.leftCols<3>() = C.transpose();
      J.rightCols<3>() = -C.transpose() * skew(c.p_W - d.X_WB[body].translation());
      M = d.H_inv[body] * J.transpose();
      r.W += J * M;
    };
    side(c.body_a, r.Ja, r.Ma);
    side(c.body_b, r.Jb, r.Mb);
    r.W(0, 0) += model.options().normal_compliance;
    r.W_inv = r.W.inverse();
    r.bias = Vector3d(c.gap > 0 ? c.gap / h : model.options().stabilisation * c.gap / h, 0, 0);
    if (r.slot_b >= 0) d.v[r.slot_b] += r.Mb * c.force;
    if (r.slot_a >= 0) d.v[r.slot_a] -= r.Ma * c.force;
  }
}

// Fewest contacts for subspace steps: below, as for one object on the shelf with the fingertip,
// Gauss-Seidel alone converges in a few sweeps and is cheaper.
constexpr std::size_t kSubspaceContacts = 16;

// Block Gauss-Seidel sweeps until a sweep changes no body's velocity by more than the tolerance
// (angular velocities counted at 0.1 m from the centre of mass).
int solve(const PhysicsModel& model, PhysicsData& d) {
  const auto& opt = model.options();
  const std::size_t n = d.rows.size();
  const int subspace_every = 1 + static_cast<int>(n / 32);
  int sweep = 0;
  for (; sweep < opt.max_iterations; ++sweep) {
    d.v_sweep = d.v;
    // Symmetric Gauss-Seidel: alternate the sweep direction (chains of contacts converge faster).
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = sweep % 2 == 0 ? k : n - 1 - k;
      PhysicsData::Row& r = d.rows[i];
      Contact& c = d.contacts[i];
      // The block's linear term: relative velocity less W times the current force.
      Vector3d u = r.bias - mul(r.W, c.force);
      if (r.slot_b >= 0) u += mul(r.Jb, d.v[r.slot_b]);
      if (r.slot_a >= 0) u -= mul(r.Ja, d.v[r.slot_a]);
      const Vector3d lambda = internal::solve_contact_block(r.W, r.W_inv, u, c.mu, c.force);
      const Vector3d delta = lambda - c.force;
      if (delta.x() == 0 && delta.y() == 0 && delta.z() == 0) continue;
      c.force = lambda;
      if (r.slot_b >= 0) add_mul(d.v[r.slot_b], r.Mb, delta, 1.0);
      if (r.slot_a >= 0) add_mul(d.v[r.slot_a], r.Ma, delta, -1.0);
    }
    double change = 0.0;
    for (std::size_t b = 0; b < d.v.size(); ++b) {
      const Vector6d dv = d.v[b] - d.v_sweep[b];
      change = std::max(
          {change, dv.head<3>().cwiseAbs().maxCoeff(), 0.1 * dv.tail<3>().cwiseAbs().maxCoeff()});
    }
    if (change <= opt.tolerance) return sweep + 1;
    // After a sweep that did not converge, a subspace step over the active contacts: after every
    // sweep from 16 to 31 contacts, every second one for more (its cost grows with the cube).
    if (n >= kSubspaceContacts && (sweep + 1) % subspace_every == 0 &&
        internal::subspace_step(d, opt.normal_compliance))
      d.diagnostics.subspace_steps++;
  }
  return -sweep;
}

}  // namespace

PhysicsData::PhysicsData(const PhysicsModel& model) {
  const std::size_t n = model.bodies().size();
  X_WB.resize(n), V_WB.assign(n, Vector6d::Zero()), external_wrench_W.assign(n, Vector6d::Zero());
  H_inv.assign(n, Matrix6d::Zero()), v.assign(n, Vector6d::Zero()), v_sweep = v;
  for (std::size_t b = 0; b < n; ++b) X_WB[b] = model.bodies()[b].X_WB_initial;
  pads.resize(model.pads().size());
  for (std::size_t p = 0; p < pads.size(); ++p) pads[p].X_WRef = X_WB[model.pads()[p]];
  if (model.fingertip() >= 0) {
    X_WRef = X_WB[model.fingertip()];
    command = HfvcCommand::velocity(Vector3d::Zero());
  }
  if (model.arm()) {
    robot = RobotData(*model.arm());
    robot.X_WBase = model.arm_base();
    q = model.arm_seed();
    tau = Eigen::VectorXd::Zero(model.arm()->nq);
    forward_kinematics(*model.arm(), robot, q);
  }
}

Eigen::Isometry3d PhysicsData::X_WO(const PhysicsModel& model, int body) const {
  return X_WB[body] * model.geometries()[model.bodies()[body].geometry].X_BG;
}

Status set_command(const PhysicsModel& model, PhysicsData& data, const HfvcCommand& command) {
  const int f = model.fingertip();
  if (f < 0) return Status::error("set_command: the world has no fingertip");
  if (command.n_velocity < 0 || command.n_velocity > 6)
    return Status::error("set_command: n_velocity must be in 0..6 (got " +
                         std::to_string(command.n_velocity) + ")");
  if (!command.T.allFinite() || !command.eta.allFinite())
    return Status::error("set_command: the command has non-finite entries");
  const double err =
      (command.T * command.T.transpose() - Matrix6d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6)
    return Status::error(
        "set_command: rows of T are not orthonormal (|T Tᵀ − I| = " + std::to_string(err) + ")");
  // Keep the reference's lead along directions that stay velocity-controlled.
  const auto Tv = command.T.topRows(command.n_velocity);
  const Vector6d e = Tv.transpose() * (Tv * reference_error(data, f, model.fingertip_spec().gains));
  data.X_WRef.translation() = data.X_WB[f].translation() + e.head<3>();
  data.X_WRef.linear() = internal::rotation_exp(e.tail<3>()) * data.X_WB[f].linear();
  data.command = command;
  return Status::ok();
}

Status solver_step(const PhysicsModel& model, PhysicsData& d, double h) {
  if (!(h > 0) || !std::isfinite(h)) return Status::error("solver step must be positive");
  for (std::size_t b = 0; b < d.external_wrench_W.size(); ++b) {
    if (!d.external_wrench_W[b].allFinite())
      return Status::error("external wrench on body '" + model.bodies()[b].name +
                           "' is not finite");
  }
  const Eigen::Isometry3d X_WRef = d.X_WRef;
  Vector6d w0 = Vector6d::Zero();
  Matrix6d K = Matrix6d::Zero();
  free_motion(model, d, h, w0, K);
  detect(model, d);
  build_rows(model, d, h);
  const int iterations = solve(model, d);
  for (const Vector6d& v : d.v) {
    if (!v.allFinite()) {
      d.X_WRef = X_WRef;
      return Status::error("solver step produced a non-finite velocity; the state is unchanged");
    }
  }
  // Integrate: positions from the new velocities (semi-implicit Euler on SE(3)).
  for (std::size_t b = 0; b < d.X_WB.size(); ++b) {
    d.V_WB[b] = d.v[b];
    d.X_WB[b].translation() += h * d.v[b].head<3>();
    const Eigen::Quaterniond q(internal::rotation_exp(h * d.v[b].tail<3>()) * d.X_WB[b].linear());
    d.X_WB[b].linear() = q.normalized().toRotationMatrix();
  }
  // The fingertip's applied and measured wrenches.
  const int f = model.fingertip();
  if (f >= 0) {
    d.applied_wrench_W = w0 - K * d.v[f];
    d.external_wrench_fingertip_W.setZero();
    for (const Contact& c : d.contacts) {
      const double sign = c.body_b == f ? 1.0 : (c.body_a == f ? -1.0 : 0.0);
      if (sign == 0.0) continue;
      const Vector3d F = sign * c.force_W();
      d.external_wrench_fingertip_W.head<3>() += F;
      d.external_wrench_fingertip_W.tail<3>() += (c.p_W - d.X_WB[f].translation()).cross(F);
    }
  }
  // The pads' contact wrenches (about each pad's centre).
  for (std::size_t p = 0; p < d.pads.size(); ++p) {
    const int body = model.pads()[p];
    Vector6d& w = d.pads[p].contact_wrench_W;
    w.setZero();
    for (const Contact& c : d.contacts) {
      const double sign = c.body_b == body ? 1.0 : (c.body_a == body ? -1.0 : 0.0);
      if (sign == 0.0) continue;
      const Vector3d F = sign * c.force_W();
      w.head<3>() += F;
      w.tail<3>() += (c.p_W - d.X_WB[body].translation()).cross(F);
    }
  }
  for (const Contact& c : d.contacts)
    d.diagnostics.max_penetration = std::max(d.diagnostics.max_penetration, -c.gap);
  d.diagnostics.solver_steps++;
  d.diagnostics.last_iterations = std::abs(iterations);
  if (iterations < 0) d.diagnostics.unconverged_steps++;
  d.time += h;
  return Status::ok();
}

namespace {

// The state a step must leave unchanged when it fails (the solver's workspace and warm starts
// aside), kept in the data's own buffers so that a warm step allocates nothing.
void save_state(PhysicsData& d) {
  PhysicsData::Saved& s = d.saved;
  s.time = d.time;
  s.X_WB.assign(d.X_WB.begin(), d.X_WB.end());
  s.V_WB.assign(d.V_WB.begin(), d.V_WB.end());
  s.contacts.assign(d.contacts.begin(), d.contacts.end());
  s.X_WRef = d.X_WRef;
  s.applied = d.applied_wrench_W;
  s.external = d.external_wrench_fingertip_W;
  s.diagnostics = d.diagnostics;
  s.pads.assign(d.pads.begin(), d.pads.end());
}

void restore_state(PhysicsData& d) {
  const PhysicsData::Saved& s = d.saved;
  d.time = s.time;
  d.X_WB.assign(s.X_WB.begin(), s.X_WB.end());
  d.V_WB.assign(s.V_WB.begin(), s.V_WB.end());
  d.contacts.assign(s.contacts.begin(), s.contacts.end());
  d.X_WRef = s.X_WRef;
  d.applied_wrench_W = s.applied;
  d.external_wrench_fingertip_W = s.external;
  d.diagnostics = s.diagnostics;
  d.pads.assign(s.pads.begin(), s.pads.end());
}

// A state the solver can step: sized for this model, finite, rotations proper, speeds below
// kMaxSpeed (a body at 1e160 m/s leaves the solver with a NaN rotation).
constexpr double kMaxSpeed = 1e4;  // m/s, rad/s

Status check_state(const PhysicsModel& model, const PhysicsData& d) {
  const std::size_t n = model.bodies().size();
  if (d.X_WB.size() != n || d.V_WB.size() != n || d.external_wrench_W.size() != n ||
      d.v.size() != n || d.H_inv.size() != n)
    return Status::error("physics step: the data has " + std::to_string(d.X_WB.size()) +
                         " bodies, the model " + std::to_string(n) +
                         " (data made from another model?)");
  if (d.pads.size() != model.pads().size())
    return Status::error("physics step: the data has " + std::to_string(d.pads.size()) +
                         " pad drives, the model " + std::to_string(model.pads().size()) + " pads");
  for (const PhysicsData::PadDrive& pad : d.pads)
    if (!pad.X_WRef.matrix().allFinite() || pad.force_limit.hasNaN() ||
        (pad.force_limit.array() < 0).any())
      return Status::error(
          "physics step: a pad's reference is not finite or its force limit is negative or NaN");
  if (model.arm() != nullptr && d.q.size() != model.arm()->nq)
    return Status::error("physics step: the data's arm configuration does not fit the model");
  for (std::size_t b = 0; b < n; ++b) {
    const std::string& name = model.bodies()[b].name;
    if (!d.X_WB[b].matrix().allFinite() || !d.V_WB[b].allFinite())
      return Status::error("physics step: body '" + name + "' has a non-finite pose or velocity");
    const Eigen::Matrix3d R = d.X_WB[b].linear();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        R.determinant() < 0)
      return Status::error("physics step: body '" + name + "' has a rotation that is not proper");
    if (d.V_WB[b].cwiseAbs().maxCoeff() > kMaxSpeed)
      return Status::error("physics step: body '" + name + "' moves faster than 1e4 m/s or rad/s");
  }
  if (!d.X_WRef.matrix().allFinite())
    return Status::error("physics step: the fingertip's reference pose is not finite");
  return Status::ok();
}

}  // namespace

Status step(const PhysicsModel& model, PhysicsData& d) {
  const auto& opt = model.options();
  PIVOT_RETURN_IF_ERROR(check_physics_options(opt));
  PIVOT_RETURN_IF_ERROR(check_state(model, d));
  const double h = opt.control_dt / opt.substeps;
  // A failed substep leaves the state as it was before the first (not after the last good one).
  save_state(d);
  for (int s = 0; s < opt.substeps; ++s) {
    Status sub = solver_step(model, d, h);
    if (sub.is_ok()) {
      for (std::size_t b = 0; b < d.X_WB.size() && sub.is_ok(); ++b)
        if (!d.X_WB[b].matrix().allFinite() || d.V_WB[b].cwiseAbs().maxCoeff() > kMaxSpeed)
          sub = Status::error("physics step: body '" + model.bodies()[b].name +
                              "' left the solver with a non-finite pose or a speed past 1e4 m/s "
                              "(forces too large for the time step?); the state is unchanged");
    }
    if (!sub.is_ok()) {
      restore_state(d);
      return sub;
    }
  }
  d.step_count++;
  const int f = model.fingertip();
  if (model.arm() && opt.arm_follows && f >= 0) {
    // Track from the last configuration; search with restarts only when tracking was lost.
    IkOptions ik;
    if (d.arm_tracking) ik.max_restarts = 0;
    const IkResult r = solve_ik(*model.arm(), d.robot, d.X_WB[f], d.q, d.q, ik);
    d.arm_tracking = r.converged;
    if (!r.converged) d.diagnostics.ik_failures++;
    compute_tip_jacobian(*model.arm(), d.robot);
    // J's rows are [angular; linear], the wrench's [force; torque].
    d.tau = d.robot.J_WTip.bottomRows<3>().transpose() * d.applied_wrench_W.head<3>() +
            d.robot.J_WTip.topRows<3>().transpose() * d.applied_wrench_W.tail<3>();
  }
  return Status::ok();
}

double mechanical_energy(const PhysicsModel& model, const PhysicsData& d) {
  double e = 0.0;
  for (std::size_t b = 0; b < model.bodies().size(); ++b) {
    const RigidBody& body = model.bodies()[b];
    if (body.driven) continue;
    const Matrix3d R = d.X_WB[b].linear();
    const Vector3d w = d.V_WB[b].tail<3>();
    e += 0.5 * body.mass * d.V_WB[b].head<3>().squaredNorm() +
         0.5 * w.dot(R * body.inertia_B * R.transpose() * w) -
         body.mass * model.options().gravity.dot(d.X_WB[b].translation());
  }
  return e;
}

}  // namespace pivot::sim
