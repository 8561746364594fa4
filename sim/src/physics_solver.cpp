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
  // f', f'' by the chain rule through a = dᵀc and b = dᵀWd, at the direction (cos θ, sin θ) = (co,
  // si); a and b are returned too.
  void derivatives(double co, double si, double& f1, double& f2, double& a, double& b) const {
    const Eigen::Vector3d d0(1.0, mu * co, mu * si), d1(0.0, -mu * si, mu * co),
        d2(0.0, -mu * co, -mu * si);
    a = d0.dot(c);
    const double a1 = d1.dot(c), a2 = d2.dot(c);
    const Eigen::Vector3d Wd0 = W * d0;
    b = d0.dot(Wd0);
    const double b1 = 2.0 * d1.dot(Wd0), b2 = 2.0 * (d2.dot(Wd0) + d1.dot(W * d1));
    f1 = -a * a1 / b + 0.5 * a * a * b1 / (b * b);
    f2 = -(a1 * a1 + a * a2) / b + 2.0 * a * a1 * b1 / (b * b) + 0.5 * a * a * b2 / (b * b) -
         a * a * b1 * b1 / (b * b * b);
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
  // Unconstrained minimum inside the cone: sticking (or a free normal push).
  const Eigen::Vector3d free = -(W_inv * c);
  const double tangential = std::sqrt(free.y() * free.y() + free.z() * free.z());
  if (free.x() >= 0 && tangential <= mu * free.x()) return free;
  // Zero is optimal when c lies in the dual cone: the contact separates.
  if (c.x() >= mu * std::sqrt(c.y() * c.y() + c.z() * c.z())) return Eigen::Vector3d::Zero();
  if (mu <= 0) return {std::max(0.0, -c.x() / W(0, 0)), 0.0, 0.0};
  // On the cone's surface: Newton on the friction angle from the last friction direction, the free
  // solution's, or against the tangential velocity, falling back to a bracketed golden search.
  const Surface s{W, c, mu};
  // The angle is carried as the unit vector (co, si) and turned by each step with
  // a renormalised series rotation (no trigonometry in the loop). On success `out` is λ.
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  const auto newton = [&](double co, double si) {
    for (int i = 0; i < 20; ++i) {
      double f1, f2, a, b;
      s.derivatives(co, si, f1, f2, a, b);
      if (!(f2 > 0) || a >= 0) return false;
      if (std::abs(f1 / f2) < 1e-13) {
        out = Eigen::Vector3d(1.0, mu * co, mu * si) * (-a / b);
        return true;
      }
      const double dt = -std::clamp(f1 / f2, -0.5, 0.5);
      const double cd = 1.0 - dt * dt / 2 + dt * dt * dt * dt / 24, sd = dt - dt * dt * dt / 6;
      const double co1 = co * cd - si * sd, si1 = si * cd + co * sd,
                   n = std::sqrt(co1 * co1 + si1 * si1);
      co = co1 / n, si = si1 / n;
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
      (unit(-c.y(), -c.z(), co, si) && newton(co, si)))
    return out;
  // Bracket the best of a few samples and the slip direction, then a golden search.
  constexpr int kSamples = 16;
  const double t_slip = std::atan2(-c.z(), -c.y());  // where dᵀc is most negative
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
