// The force QP of HFVC synthesis, step 3 (hfvc_shelf.hpp), assembled from its physical inputs
// alone, so that tests can hold its matrices against ones assembled by hand.
//
// Variables x = [λ_env (3 per environment contact) | λ_hand (3 per hand point) | α (one weight per
// acceleration generator) | s (6 balance slacks)], forces in W (N) on the object.
// Rows, in order:
//   0–5   the object's quasi-dynamic balance Σλ − m Σα_k a_k + s = −m g (forces) and
//         Σ r×λ − I Σα_k ω̇_k + s = 0 (torques about its centre);
//   then per environment contact: a sticking one P rows of its friction pyramid (d_j − μ cos(π/P)
//   n)·λ
//         ≤ 0; a sliding one 2 rows putting its tangential force on the cone's edge against the
//         slip, (t_j + μ (t_j·s) n)·λ = 0, and 1 row n·λ ≥ 0;
//   then per hand point P rows of its pyramid;
//   last  the hand's total normal force Σ n_h·λ_h ≥ the floor.
// Objective: Σ‖λ_env,i − f_des n_i‖² + ‖λ_hand‖² + 10⁻³‖α‖² + 10⁷‖s‖².
#pragma once

#include <Eigen/Core>
#include <vector>

#include "ipopt_qp.hpp"
#include "pivot/hfvc.hpp"

namespace pivot::internal {

// An environment contact as the force QP sees it.
struct ForceQpContact {
  Eigen::Vector3d r_W = Eigen::Vector3d::Zero();   // contact point minus the object's centre (m)
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  // the environment's normal, into the object
  double mu = 0.5;
  bool sliding = false;
  Eigen::Vector3d slip_W = Eigen::Vector3d::Zero();  // sliding: unit tangent of the point's slip
};

struct ForceQpInput {
  std::vector<ForceQpContact> environment;  // the non-separating contacts
  std::vector<Eigen::Vector3d> hand_r_W;    // the hand's points minus the object's centre (m)
  Eigen::Vector3d hand_n_W = Eigen::Vector3d::UnitX();  // the hand's normal, into the object
  std::vector<Vector6d> generators;  // acceleration directions [linear (m/s²); angular (rad/s²)]
  double mass = 0.0;                 // kg
  Eigen::Matrix3d inertia_W = Eigen::Matrix3d::Zero();  // about the centre, in W (kg m²)
  double gravity = 9.81;                                // m/s², along −z_W
  int pyramid_sides = 8;
  double hand_friction = 1.0;          // the coefficient the hand's pyramids use
  double min_hand_normal_force = 0.2;  // N, the floor of the total
  double desired_normal_force = 1.0;   // N, per environment contact
  double max_acceleration = 2.0;       // bound on each generator's weight
};

// Where the blocks of x and of the rows start.
struct ForceQpLayout {
  int environment = 0, hand_points = 0, generators = 0;
  int hand_column = 0, generator_column = 0, slack_column = 0, variables = 0;
  int hand_pyramid_row = 0, hand_normal_row = 0, rows = 0;
};

inline constexpr double kForceQpSlackWeight = 1e7;  // per (N or N·m)² of balance residual

// What a synthesizer keeps between steps so that it does not build these afresh.
struct ForceQpWorkspace {
  ForceQpInput input;
  QpProblem problem;
};

// Fills `qp` (resized) and returns the layout.
ForceQpLayout build_force_qp(const ForceQpInput& input, QpProblem& qp);

}  // namespace pivot::internal
