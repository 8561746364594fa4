// Internals of the contact engine shared with its tests.
#pragma once

#include <Eigen/Core>

namespace pivot::sim {
struct PhysicsData;
}

namespace pivot::sim::internal {

// The exact solution of one contact's block problem:
//   minimise ½ λᵀ W λ + cᵀ λ  subject to  ‖(λ1, λ2)‖ <= mu λ0
// for a symmetric positive-definite 3×3 W (λ0 normal, λ1, λ2 tangential). Interior, zero and
// cone-surface solutions are found in closed form or by safeguarded Newton on the friction angle.
// W_inv is W's inverse; `previous` (the last solution, may be zero) seeds the friction angle.
[[nodiscard]] Eigen::Vector3d solve_contact_block(const Eigen::Matrix3d& W,
                                                  const Eigen::Matrix3d& W_inv,
                                                  const Eigen::Vector3d& c, double mu,
                                                  const Eigen::Vector3d& previous);
[[nodiscard]] Eigen::Vector3d solve_contact_block(const Eigen::Matrix3d& W,
                                                  const Eigen::Vector3d& c, double mu);

// One subspace step of the contact problem in `data` (rows built, forces and velocities of the
// current sweep): Newton on the active contacts — sticking ones with all three components free,
// sliding ones along their current force direction, open ones held at zero — with the normal
// `compliance` as a proximal term, then the longest step along it (at most the full one) that
// keeps every force in its cone. Never increases the problem's objective. Returns whether a step
// was taken (false: no active contact, or a singular reduced matrix).
bool subspace_step(PhysicsData& data, double compliance);

// Unit tangents t1, t2 completing n to a right-handed frame, the same for the same n.
void tangent_basis(const Eigen::Vector3d& n, Eigen::Vector3d& t1, Eigen::Vector3d& t2);

// exp of the rotation vector w (axis times angle).
[[nodiscard]] Eigen::Matrix3d rotation_exp(const Eigen::Vector3d& w);

}  // namespace pivot::sim::internal
