// The contact solve's subspace step: Newton on the currently active contacts (sticking ones with
// all three force components free, sliding ones along their current friction direction, open ones
// held at zero), one dense Cholesky solve, then the longest step along it that keeps every force
// in its cone. Between Gauss-Seidel sweeps it carries forces through chains of contacts at once.
#include <algorithm>
#include <cmath>

#include "physics_internal.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim::internal {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// The rigid relative velocity of a contact: bias + J_b v_b − J_a v_a (the gradient of the
// problem's objective without the compliance).
Vector3d relative_velocity(const PhysicsData::Row& r, const std::vector<Vector6d>& v) {
  Vector3d u = r.bias;
  if (r.slot_b >= 0) u.noalias() += r.Jb * v[r.slot_b];
  if (r.slot_a >= 0) u.noalias() -= r.Ja * v[r.slot_a];
  return u;
}

// The Delassus block J_i H⁻¹ J_jᵀ of two contacts through the bodies they share; false if none.
bool coupling(const PhysicsData::Row& ri, const PhysicsData::Row& rj, Matrix3d& A) {
  A.setZero();
  bool shared = false;
  const int bi[2] = {ri.slot_a, ri.slot_b}, bj[2] = {rj.slot_a, rj.slot_b};
  const Eigen::Matrix<double, 3, 6>* Ji[2] = {&ri.Ja, &ri.Jb};
  const Eigen::Matrix<double, 6, 3>* Mj[2] = {&rj.Ma, &rj.Mb};
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      if (bi[a] < 0 || bi[a] != bj[b]) continue;
      const double sign = a == b ? 1.0 : -1.0;  // side a enters with −J
      A.noalias() += sign * (*Ji[a]) * (*Mj[b]);
      shared = true;
    }
  }
  return shared;
}

// In-place Cholesky of the m×m row-major K (lower triangle used), then K x = r solved in r.
bool cholesky_solve(std::vector<double>& K, std::vector<double>& r, int m) {
  for (int j = 0; j < m; ++j) {
    double* Kj = &K[static_cast<std::size_t>(j) * m];
    double d = Kj[j];
    for (int k = 0; k < j; ++k) d -= Kj[k] * Kj[k];
    if (!(d > 0)) return false;
    const double l = std::sqrt(d);
    Kj[j] = l;
    for (int i = j + 1; i < m; ++i) {
      double* Ki = &K[static_cast<std::size_t>(i) * m];
      double s = Ki[j];
      for (int k = 0; k < j; ++k) s -= Ki[k] * Kj[k];
      Ki[j] = s / l;
    }
  }
  for (int i = 0; i < m; ++i) {  // L y = r
    const double* Ki = &K[static_cast<std::size_t>(i) * m];
    double s = r[i];
    for (int k = 0; k < i; ++k) s -= Ki[k] * r[k];
    r[i] = s / Ki[i];
  }
  for (int i = m - 1; i >= 0; --i) {  // Lᵀ x = y
    double s = r[i];
    for (int k = i + 1; k < m; ++k) s -= K[static_cast<std::size_t>(k) * m + i] * r[k];
    r[i] = s / K[static_cast<std::size_t>(i) * m + i];
  }
  return true;
}

// The largest α in [0, 1] keeping l + α·dl in the cone ‖λ_t‖ <= μ λ_n, for l strictly inside.
double cone_step(const Vector3d& l, const Vector3d& dl, double mu) {
  const Vector3d e = l + dl;
  if (e.x() >= 0 && std::hypot(e.y(), e.z()) <= mu * e.x()) return 1.0;
  // q(α) = μ²(l_n + α dl_n)² − ‖l_t + α dl_t‖², q(0) > 0: its first positive root.
  const double mu2 = mu * mu;
  const double a = mu2 * dl.x() * dl.x() - dl.y() * dl.y() - dl.z() * dl.z();
  const double b = 2.0 * (mu2 * l.x() * dl.x() - l.y() * dl.y() - l.z() * dl.z());
  const double c = mu2 * l.x() * l.x() - l.y() * l.y() - l.z() * l.z();
  if (!(c > 0)) return 0.0;
  double root = 1.0;
  const auto take = [&](double x) {
    if (x > 0 && x < root) root = x;
  };
  if (a == 0) {
    if (b < 0) take(-c / b);
  } else {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0) {
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      if (q != 0) take(q / a), take(c / q);
    }
  }
  return root;
}

// The Euclidean projection of l on the cone ‖λ_t‖ <= μ λ_n.
Vector3d project_on_cone(const Vector3d& l, double mu) {
  const double t = std::hypot(l.y(), l.z());
  if (t <= mu * l.x()) return l;
  if (mu * t <= -l.x() || t == 0) return Vector3d::Zero();
  const double n = (l.x() + mu * t) / (1 + mu * mu);
  return {n, mu * n * l.y() / t, mu * n * l.z() / t};
}

// The change of the rigid objective ½λᵀJH⁻¹Jᵀλ + bᵀλ when the forces change by dl (open contacts
// have dl = 0): uᵀdl + ½ dlᵀ J H⁻¹ Jᵀ dl, with dv = H⁻¹ Jᵀ dl accumulated per body.
double objective_change(PhysicsData& d, const std::vector<Vector3d>& dl) {
  auto& w = d.subspace;
  std::fill(w.dv.begin(), w.dv.end(), Vector6d::Zero());
  double linear = 0.0;
  for (std::size_t i = 0; i < d.rows.size(); ++i) {
    if (w.size[i] == 0) continue;
    const PhysicsData::Row& r = d.rows[i];
    linear += w.u[i].dot(dl[i]);
    if (r.slot_b >= 0) w.dv[r.slot_b].noalias() += r.Mb * dl[i];
    if (r.slot_a >= 0) w.dv[r.slot_a].noalias() -= r.Ma * dl[i];
  }
  double quadratic = 0.0;
  for (std::size_t i = 0; i < d.rows.size(); ++i) {
    if (w.size[i] == 0) continue;
    const PhysicsData::Row& r = d.rows[i];
    Vector3d du = Vector3d::Zero();
    if (r.slot_b >= 0) du.noalias() += r.Jb * w.dv[r.slot_b];
    if (r.slot_a >= 0) du.noalias() -= r.Ja * w.dv[r.slot_a];
    quadratic += dl[i].dot(du);
  }
  return linear + 0.5 * quadratic;
}

}  // namespace

bool subspace_step(PhysicsData& d, double compliance) {
  auto& w = d.subspace;
  const std::size_t n = d.rows.size();
  w.P.resize(n), w.size.resize(n), w.offset.resize(n), w.u.resize(n), w.step.resize(n);
  w.projected.resize(n), w.best.resize(n), w.dv.resize(d.v.size());
  // Each contact's basis: sticking I (3 free components), sliding its force direction, open none.
  int m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Contact& c = d.contacts[i];
    const Vector3d& l = c.force;
    w.u[i] = relative_velocity(d.rows[i], d.v);
    w.offset[i] = m;
    w.size[i] = 0;
    if (!(l.x() > 0)) continue;
    if (std::hypot(l.y(), l.z()) < c.mu * l.x() * (1 - 1e-9)) {
      w.P[i].setIdentity();
      w.size[i] = 3;
    } else {
      w.P[i].setZero();
      w.P[i].col(0) = l / l.x();
      w.size[i] = 1;
    }
    m += w.size[i];
  }
  if (m == 0) return false;
  // The reduced rigid system Pᵀ J H⁻¹ Jᵀ P δ = −Pᵀu over contacts that share a body.
  const std::size_t mm = static_cast<std::size_t>(m) * m;
  if (w.K0.size() < mm) w.K0.resize(mm), w.K.resize(mm);
  if (w.r0.size() < static_cast<std::size_t>(m)) w.r0.resize(m), w.r.resize(m);
  std::fill(w.K0.begin(), w.K0.begin() + static_cast<std::ptrdiff_t>(mm), 0.0);
  Matrix3d A;
  for (std::size_t i = 0; i < n; ++i) {
    const int si = w.size[i], oi = w.offset[i];
    if (si == 0) continue;
    const Vector3d r = w.P[i].transpose() * w.u[i];
    for (int a = 0; a < si; ++a) w.r0[oi + a] = -r[a];
    for (std::size_t j = i; j < n; ++j) {
      const int sj = w.size[j], oj = w.offset[j];
      if (sj == 0 || !coupling(d.rows[i], d.rows[j], A)) continue;
      const Matrix3d B = w.P[i].transpose() * A * w.P[j];
      for (int a = 0; a < si; ++a) {
        for (int b = 0; b < sj; ++b) {
          if (i == j && b > a) continue;
          const double x = i == j ? 0.5 * (B(a, b) + B(b, a)) : B(a, b);
          w.K0[static_cast<std::size_t>(oi + a) * m + oj + b] = x;
          w.K0[static_cast<std::size_t>(oj + b) * m + oi + a] = x;
        }
      }
    }
  }
  double diag = 0.0;
  for (int k = 0; k < m; ++k) diag = std::max(diag, w.K0[static_cast<std::size_t>(k) * m + k]);
  // Two Newton directions: with the compliance as a proximal term on the normals (it moves the
  // well-determined forces, as a sweep would, all at once), and rigid (it also follows a
  // redundant set of contacts to where one of them opens or slips). A relative 1e-10 on the
  // diagonal keeps redundant tangential directions solvable. The better candidate step is taken.
  double best = 0.0;
  bool have = false;
  for (const double prox : {compliance, 0.0}) {
    std::copy(w.K0.begin(), w.K0.begin() + static_cast<std::ptrdiff_t>(mm), w.K.begin());
    std::copy(w.r0.begin(), w.r0.begin() + m, w.r.begin());
    for (std::size_t i = 0; i < n; ++i)
      if (w.size[i] > 0) w.K[static_cast<std::size_t>(w.offset[i]) * (m + 1)] += prox;
    for (int k = 0; k < m; ++k) w.K[static_cast<std::size_t>(k) * (m + 1)] += 1e-10 * diag;
    if (!cholesky_solve(w.K, w.r, m)) continue;
    // The full step projected on the cones, and the longest feasible step along the direction
    // (at most the full one), which always lowers the objective.
    double alpha = 1.0;
    for (std::size_t i = 0; i < n; ++i) {
      const int si = w.size[i], oi = w.offset[i];
      const Contact& c = d.contacts[i];
      w.step[i].setZero();
      for (int a = 0; a < si; ++a) w.step[i] += w.P[i].col(a) * w.r[oi + a];
      if (si == 3) alpha = std::min(alpha, cone_step(c.force, w.step[i], c.mu));
      if (si == 1 && w.r[oi] < 0) alpha = std::min(alpha, -c.force.x() / w.r[oi]);
      w.projected[i] = project_on_cone(c.force + w.step[i], c.mu) - c.force;
    }
    const double gain_projected = objective_change(d, w.projected);
    if (gain_projected < best) best = gain_projected, have = true, w.best.swap(w.projected);
    if (alpha > 0 && std::isfinite(alpha)) {
      for (std::size_t i = 0; i < n; ++i) w.step[i] *= alpha;
      const double gain_step = objective_change(d, w.step);
      if (gain_step < best) best = gain_step, have = true, w.best.swap(w.step);
    }
  }
  if (!have) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (w.size[i] == 0) continue;
    const Vector3d& dl = w.best[i];
    Contact& c = d.contacts[i];
    const PhysicsData::Row& r = d.rows[i];
    c.force += dl;
    if (r.slot_b >= 0) d.v[r.slot_b].noalias() += r.Mb * dl;
    if (r.slot_a >= 0) d.v[r.slot_a].noalias() -= r.Ma * dl;
  }
  return true;
}

}  // namespace pivot::sim::internal
