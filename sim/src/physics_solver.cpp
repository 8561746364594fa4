// The contact engine's per-contact block solve and small rotation helpers.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "physics_internal.hpp"

namespace pivot::sim::internal {

namespace {

// Along the cone surface direction d(θ) = (1, μ cos θ, μ sin θ) the best λ is s·d with
// s = max(0, −dᵀc / dᵀWd); its objective is f(θ) = −(dᵀc)² / (2 dᵀWd) where dᵀc < 0.
struct Surface {
  const Eigen::Matrix3d& W;
  const Eigen::Vector3d& c;
  double mu;

  [[nodiscard]] Eigen::Vector3d d(double t) const {
    return {1.0, mu * std::cos(t), mu * std::sin(t)};
  }
  [[nodiscard]] double f(double t) const {
    const Eigen::Vector3d dd = d(t);
    const double a = dd.dot(c);
    return a < 0 ? -a * a / (2.0 * dd.dot(W * dd)) : 0.0;
  }
  [[nodiscard]] Eigen::Vector3d lambda(double t) const {
    const Eigen::Vector3d dd = d(t);
    return dd * std::max(0.0, -dd.dot(c) / dd.dot(W * dd));
  }
};

double golden_minimum(const Surface& s, double lo, double hi) {
  constexpr double kInv = 0.6180339887498949;
  double x1 = hi - kInv * (hi - lo), x2 = lo + kInv * (hi - lo);
  double f1 = s.f(x1), f2 = s.f(x2);
  for (int i = 0; i < 60 && hi - lo > 1e-12; ++i) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - kInv * (hi - lo), f1 = s.f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + kInv * (hi - lo), f2 = s.f(x2);
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

Eigen::Vector3d solve_contact_block(const Eigen::Matrix3d& W, const Eigen::Vector3d& c, double mu) {
  return solve_contact_block(W, W.inverse(), c, mu, Eigen::Vector3d::Zero());
}

Eigen::Vector3d solve_contact_block(const Eigen::Matrix3d& W, const Eigen::Matrix3d& W_inv,
                                    const Eigen::Vector3d& c, double mu,
                                    const Eigen::Vector3d& previous) {
  const double c0 = c.x(), c1 = c.y(), c2 = c.z();
  // Zero is optimal (and, W being positive definite, the only optimum) when c lies in the dual
  // cone: the contact separates. Tested first: it is the cheapest and open contacts are common.
  if (c0 >= mu * std::sqrt(c1 * c1 + c2 * c2)) return Eigen::Vector3d::Zero();
  // Unconstrained minimum inside the cone: sticking (or a free normal push).
  const Eigen::Vector3d free(-(W_inv(0, 0) * c0 + W_inv(0, 1) * c1 + W_inv(0, 2) * c2),
                             -(W_inv(1, 0) * c0 + W_inv(1, 1) * c1 + W_inv(1, 2) * c2),
                             -(W_inv(2, 0) * c0 + W_inv(2, 1) * c1 + W_inv(2, 2) * c2));
  const double tangential = std::sqrt(free.y() * free.y() + free.z() * free.z());
  if (free.x() >= 0 && tangential <= mu * free.x()) return free;
  if (mu <= 0) return {std::max(0.0, -c0 / W(0, 0)), 0.0, 0.0};
  // On the cone's surface: Newton on the friction angle from the last friction direction, the free
  // solution's, or against the tangential velocity, falling back to a bracketed golden search.
  // The angle is carried as the unit vector (co, si) and turned by each step with a renormalised
  // series rotation (no trigonometry in the loop); f' and f'' come by the chain rule through
  // a = dᵀc and b = dᵀWd, written out in W's six entries. On success `out` is λ.
  const double w00 = W(0, 0), w01 = W(0, 1), w02 = W(0, 2), w11 = W(1, 1), w12 = W(1, 2),
               w22 = W(2, 2);
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  const auto newton = [&](double co, double si) {
    for (int i = 0; i < 20; ++i) {
      // d0 = (1, μco, μsi), d1 = d0' = (0, −μsi, μco), d2 = d0'' = −(d0 − e0).
      const double p = co * c1 + si * c2, q = co * c2 - si * c1;
      const double a = c0 + mu * p, a1 = mu * q, a2 = -mu * p;
      if (a >= 0) return false;
      const double g0 = w00 + mu * (co * w01 + si * w02), g1 = w01 + mu * (co * w11 + si * w12),
                   g2 = w02 + mu * (co * w12 + si * w22);  // W d0
      const double gt = co * g1 + si * g2;
      const double b = g0 + mu * gt, b1 = 2.0 * mu * (co * g2 - si * g1);
      const double d1Wd1 = mu * mu * (si * si * w11 - 2.0 * si * co * w12 + co * co * w22);
      const double b2 = 2.0 * (d1Wd1 - mu * gt);
      const double ib = 1.0 / b;
      const double f1 = -a * a1 * ib + 0.5 * a * a * b1 * ib * ib;
      const double f2 = -(a1 * a1 + a * a2) * ib + 2.0 * a * a1 * b1 * ib * ib +
                        0.5 * a * a * b2 * ib * ib - a * a * b1 * b1 * ib * ib * ib;
      if (!(f2 > 0)) return false;
      const double dt = -std::clamp(f1 / f2, -0.5, 0.5);
      const double dt2 = dt * dt;
      const double cd = 1.0 - dt2 * 0.5 + dt2 * dt2 * (1.0 / 24), sd = dt - dt2 * dt * (1.0 / 6);
      const double co1 = co * cd - si * sd, si1 = si * cd + co * sd;
      // The series keeps the length to 1 + O(dt⁶): renormalise only after large turns.
      const double inv_n = std::abs(dt) < 1e-3 ? 1.0 : 1.0 / std::sqrt(co1 * co1 + si1 * si1);
      co = co1 * inv_n, si = si1 * inv_n;
      // Converged: Newton's error after a step of 1e-8 rad is of order 1e-16 rad.
      if (std::abs(dt) < 1e-8) {
        const double a_end = c0 + mu * (co * c1 + si * c2);
        const double b_end = w00 + 2.0 * mu * (co * w01 + si * w02) +
                             mu * mu * (co * co * w11 + 2.0 * co * si * w12 + si * si * w22);
        if (a_end >= 0) return false;
        out = Eigen::Vector3d(1.0, mu * co, mu * si) * (-a_end / b_end);
        return true;
      }
    }
    return false;
  };
  const auto unit = [](double y, double z, double& co, double& si) {
    const double n = std::sqrt(y * y + z * z);
    if (!(n > 1e-300)) return false;
    co = y / n, si = z / n;
    return true;
  };
  const bool was_sliding =
      previous.x() > 0 && std::sqrt(previous.y() * previous.y() + previous.z() * previous.z()) >=
                              mu * previous.x() * (1 - 1e-9);
  double co, si;
  if ((was_sliding && unit(previous.y(), previous.z(), co, si) && newton(co, si)) ||
      (unit(free.y(), free.z(), co, si) && newton(co, si)) ||
      (unit(-c1, -c2, co, si) && newton(co, si)))
    return out;
  const Surface s{W, c, mu};
  // Bracket the best of a few samples and the slip direction, then a golden search.
  constexpr int kSamples = 16;
  const double t_slip = std::atan2(-c2, -c1);  // where dᵀc is most negative
  double best_t = t_slip, best_f = s.f(t_slip);
  for (int k = 0; k < kSamples; ++k) {
    const double tk = 2.0 * std::numbers::pi * k / kSamples;
    const double fk = s.f(tk);
    if (fk < best_f) best_f = fk, best_t = tk;
  }
  const double h = 2.0 * std::numbers::pi / kSamples;
  return s.lambda(golden_minimum(s, best_t - h, best_t + h));
}

void tangent_basis(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2) {
  const Eigen::Vector3d a =
      std::abs(n.x()) < 0.57 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  t1 = a.cross(n).normalized();
  t2 = n.cross(t1);
}

Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    R(0, 1) = -w.z(), R(0, 2) = w.y(), R(1, 0) = w.z(), R(1, 2) = -w.x(), R(2, 0) = -w.y(),
         R(2, 1) = w.x();
    return R;
  }
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace pivot::sim::internal
