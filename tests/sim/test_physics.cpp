// The contact engine against mechanics with known answers: Coulomb friction on an incline and
// under a horizontal push, the stopping distance of a sliding box, the tip-or-slide threshold of a
// pushed box, pivoting against a wall; rest without drift, bounded penetration, no energy gain,
// determinism and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>

#include "alloc_counter.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim {
namespace {

constexpr double kG = 9.81;

Eigen::Isometry3d at(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

// A 2 m × 2 m ground whose top surface is z = 0 (geometry 0); optionally a wall whose face is
// x = 0 and which fills x < 0 (geometry 1).
struct World {
  PhysicsModel model;
  int ground = 0, wall = -1, box = -1;
};

World ground_world(const PhysicsOptions& options, bool with_wall = false) {
  World w{PhysicsModel(options)};
  EXPECT_TRUE(
      w.model
          .add_static_box("ground", at(0, 0, -0.05), {2, 2, 0.1}, Material::kShelfBottom, &w.ground)
          .is_ok());
  if (with_wall) {
    EXPECT_TRUE(w.model
                    .add_static_box("wall", at(-0.05, 0, 0.25), {0.1, 2, 0.5}, Material::kShelfWall,
                                    &w.wall)
                    .is_ok());
  }
  return w;
}

PhysicsOptions dynamic_options() {
  PhysicsOptions o;
  o.inertia = true;
  return o;
}

double rotation_angle(const Eigen::Isometry3d& X) { return Eigen::AngleAxisd(X.linear()).angle(); }

// --- friction on an incline (gravity tilted by θ about y) ----------------------------------------

double incline_displacement(double mu, double tan_theta, bool inertia, double seconds) {
  PhysicsOptions o;
  o.inertia = inertia;
  const double theta = std::atan(tan_theta);
  o.gravity = Eigen::Vector3d(kG * std::sin(theta), 0, -kG * std::cos(theta));
  World w = ground_world(o);
  EXPECT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
  EXPECT_TRUE(w.model.set_pair_friction(w.ground, w.model.bodies()[w.box].geometry, mu).is_ok());
  PhysicsData d(w.model);
  const int steps = static_cast<int>(std::lround(seconds / o.control_dt));
  for (int i = 0; i < steps; ++i) EXPECT_TRUE(step(w.model, d).is_ok());
  EXPECT_EQ(d.diagnostics.unconverged_steps, 0u) << "mu " << mu << " tan " << tan_theta;
  return d.X_WB[w.box].translation().x();
}

TEST(Physics, BoxOnInclineSticksBelowTheFrictionAngle) {
  for (const double mu : {0.3, 0.5, 0.8}) {
    for (const bool inertia : {false, true}) {
      const double x = incline_displacement(mu, mu - 0.05, inertia, 5.0);
      EXPECT_LT(std::abs(x), 1e-4) << "mu " << mu << " inertia " << inertia;
    }
  }
}

TEST(Physics, BoxOnInclineSlidesAboveTheFrictionAngleWithTheAnalyticAcceleration) {
  for (const double mu : {0.3, 0.5, 0.8}) {
    const double tan_theta = mu + 0.05, theta = std::atan(tan_theta), t = 1.0;
    const double a = kG * (std::sin(theta) - mu * std::cos(theta));
    const double x = incline_displacement(mu, tan_theta, true, t);
    EXPECT_NEAR(x, 0.5 * a * t * t, 0.05 * 0.5 * a * t * t) << "mu " << mu;
    // Quasi-dynamic: each solver step's velocity is h times the acceleration.
    const double h = PhysicsOptions{}.control_dt / PhysicsOptions{}.substeps;
    EXPECT_NEAR(incline_displacement(mu, tan_theta, false, t), a * h * t, 0.05 * a * h * t)
        << "quasi-dynamic, mu " << mu;
  }
}

// --- a horizontal push by the fingertip under force control --------------------------------------

TEST(Physics, PushedBoxStartsSlidingAtMuMg) {
  for (const double mu : {0.3, 0.5}) {
    World w = ground_world(dynamic_options());
    const double m = 0.5;
    ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, m, at(0, 0, 0.025), &w.box).is_ok());
    ASSERT_TRUE(w.model.set_pair_friction(w.ground, w.model.bodies()[w.box].geometry, mu).is_ok());
    FingertipSpec tip;
    ASSERT_TRUE(w.model.add_fingertip(tip, at(-0.05 - tip.radius, 0, 0.02)).is_ok());
    PhysicsData d(w.model);
    // Force control along +x, every other direction held still; the force ramps at 0.5 N/s.
    HfvcCommand c;
    c.n_velocity = 5;
    c.T.setZero();
    for (int k = 0; k < 5; ++k) c.T(k, k + 1) = 1.0;
    c.T(5, 0) = 1.0;
    double onset = -1.0;
    for (int i = 0; i < 1000 && onset < 0; ++i) {
      c.eta.setZero();
      c.eta[5] = 0.5 * d.time;
      ASSERT_TRUE(set_command(w.model, d, c).is_ok());
      ASSERT_TRUE(step(w.model, d).is_ok());
      if (d.V_WB[w.box].head<3>().norm() > 1e-3) onset = -d.external_wrench_fingertip_W.x();
    }
    EXPECT_NEAR(onset, mu * m * kG, 0.05 * mu * m * kG) << "mu " << mu;
  }
}

// --- stopping distance with inertia --------------------------------------------------------------

TEST(Physics, SlidingBoxStopsAfterTheAnalyticDistance) {
  for (const double v0 : {0.3, 0.6}) {
    World w = ground_world(dynamic_options());
    ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
    PhysicsData d(w.model);
    d.V_WB[w.box][0] = v0;
    for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
    const double mu = 0.5, expected = v0 * v0 / (2 * mu * kG);
    EXPECT_NEAR(d.X_WB[w.box].translation().x(), expected, 0.05 * expected) << "v0 " << v0;
    EXPECT_LT(d.V_WB[w.box].norm(), 1e-6);
    // The floor's four contacts stay while it slides.
    EXPECT_EQ(d.contacts.size(), 4u);
  }
}

// --- tip or slide
// ---------------------------------------------------------------------------------

TEST(Physics, PushedTallBoxTipsAboveAndSlidesBelowTheThreshold) {
  const double width = 0.05, height = 0.15, push_height = 0.10;
  const double threshold = width / (2 * push_height);  // 0.25
  for (const double ratio : {0.6, 0.8, 1.2, 1.4}) {
    const double mu = threshold * ratio;
    World w = ground_world(dynamic_options());
    ASSERT_TRUE(
        w.model.add_box("box", {width, 0.06, height}, 0.3, at(0, 0, height / 2), &w.box).is_ok());
    ASSERT_TRUE(w.model.set_pair_friction(w.ground, w.model.bodies()[w.box].geometry, mu).is_ok());
    FingertipSpec tip;
    ASSERT_TRUE(w.model.add_fingertip(tip, at(-width / 2 - tip.radius, 0, push_height)).is_ok());
    const int tip_geometry = w.model.bodies()[w.model.fingertip()].geometry;
    ASSERT_TRUE(
        w.model.set_pair_friction(tip_geometry, w.model.bodies()[w.box].geometry, 0.0).is_ok());
    PhysicsData d(w.model);
    ASSERT_TRUE(set_command(w.model, d, HfvcCommand::velocity({0.02, 0, 0})).is_ok());
    for (int i = 0; i < 150; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
    const double tilt = rotation_angle(d.X_WB[w.box]) * 180 / std::numbers::pi;
    const double moved = d.X_WB[w.box].translation().x();
    if (ratio > 1) {
      EXPECT_GT(tilt, 10.0) << "mu " << mu << " should tip";
    } else {
      EXPECT_LT(tilt, 1.0) << "mu " << mu << " should slide";
      EXPECT_GT(moved, 0.01) << "mu " << mu << " should slide";
    }
  }
}

// --- pivoting against a wall ---------------------------------------------------------------------

TEST(Physics, BoxPushedAtItsTopEdgeTowardsAWallPivotsAndEndsStandingAgainstIt) {
  World w = ground_world(dynamic_options(), true);
  const double L = 0.10, H = 0.04;
  ASSERT_TRUE(
      w.model.add_box("box", {L, 0.08, H}, 0.1, at(L / 2 + 1e-4, 0, H / 2), &w.box).is_ok());
  FingertipSpec tip;
  ASSERT_TRUE(w.model.add_fingertip(tip, at(L + tip.radius + 1e-4, 0, H - tip.radius)).is_ok());
  PhysicsData d(w.model);
  // Velocity up, force towards the wall: the far top edge is lifted while the box is pressed
  // against the wall, so it turns about the wall-floor corner.
  HfvcCommand c;
  c.n_velocity = 5;
  c.T.setZero();
  c.T(0, 2) = 1, c.T(1, 1) = 1, c.T(2, 3) = 1, c.T(3, 4) = 1, c.T(4, 5) = 1, c.T(5, 0) = 1;
  c.eta << 0.03, 0, 0, 0, 0, -3.0;
  ASSERT_TRUE(set_command(w.model, d, c).is_ok());
  for (int i = 0; i < 400; ++i) {
    ASSERT_TRUE(step(w.model, d).is_ok());
    const Eigen::Vector3d x_axis = d.X_WB[w.box].linear().col(0);
    if (std::abs(x_axis.z()) > std::sin(75 * std::numbers::pi / 180)) break;
  }
  // Move the fingertip away and let the box settle.
  ASSERT_TRUE(set_command(w.model, d, HfvcCommand::velocity({0.05, 0, 0.05})).is_ok());
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
  const Eigen::Isometry3d X = d.X_WB[w.box];
  EXPECT_GT(std::abs(X.linear().col(0).z()), std::cos(2 * std::numbers::pi / 180))
      << "the box's long axis is vertical";
  EXPECT_NEAR(X.translation().z(), L / 2, 1e-3) << "it stands on its end";
  EXPECT_NEAR(X.translation().x(), H / 2, 2e-3) << "against the wall";
  EXPECT_LT(d.V_WB[w.box].norm(), 1e-3);
}

// --- a chain of boxes pushed along the floor -----------------------------------------------------

TEST(Physics, ChainOfThreeBoxesPushedAlongTheFloorConvergesAndNeedsTheSumOfTheirFriction) {
  // Three boxes of different masses in a row 1 mm apart, pushed by the fingertip at 2 cm/s along
  // +x: they close up, slide together at the commanded speed, and the fingertip's force is
  // Σ μ m_i g.
  World w = ground_world(dynamic_options());
  const Eigen::Vector3d size(0.0927, 0.1763, 0.0451);
  const double masses[3] = {0.514, 0.3, 0.7}, mu = 0.5, speed = 0.02;
  int boxes[3];
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(w.model
                    .add_box("box" + std::to_string(i), size, masses[i],
                             at(i * (size.x() + 0.001), 0, size.z() / 2), &boxes[i])
                    .is_ok());
  }
  FingertipSpec tip;
  ASSERT_TRUE(w.model.add_fingertip(tip, at(-size.x() / 2 - tip.radius - 1e-4, 0, 0.02)).is_ok());
  PhysicsData d(w.model);
  ASSERT_TRUE(set_command(w.model, d, HfvcCommand::velocity({speed, 0, 0})).is_ok());
  // The drive's lead builds up to Σ μ m_i g (about 1.3 s), the chain breaks away and settles;
  // then 1.5 s of steady sliding are measured.
  double force = 0.0, sweeps = 0.0;
  const int settle = 300, steps = 150;
  for (int i = 0; i < settle + steps; ++i) {
    ASSERT_TRUE(step(w.model, d).is_ok());
    sweeps += d.diagnostics.last_iterations;
    if (i < settle) continue;
    force += -d.external_wrench_fingertip_W.x();
    for (int k = 0; k < 3; ++k) {  // together, at the commanded speed (the drive still rings)
      EXPECT_NEAR(d.V_WB[boxes[k]].x(), speed, 0.03 * speed) << "box " << k << " step " << i;
      EXPECT_NEAR(d.V_WB[boxes[k]].x(), d.V_WB[boxes[0]].x(), 1e-4) << "box " << k;
    }
  }
  // Quasi-static sliding: the push balances the floor friction of all three, Σ μ m_i g.
  const double expected = mu * kG * (masses[0] + masses[1] + masses[2]);
  EXPECT_NEAR(force / steps, expected, 0.02 * expected);
  for (int k = 0; k + 1 < 3; ++k) {
    const double gap =
        d.X_WB[boxes[k + 1]].translation().x() - d.X_WB[boxes[k]].translation().x() - size.x();
    EXPECT_LT(std::abs(gap), 1e-3) << "boxes " << k << " and " << k + 1 << " touch";
  }
  // The solve converges through closing, breakaway and sliding: few solver steps at the sweep cap
  // and few sweeps on average (block Gauss-Seidel alone: 270 of 2,250 at the cap, 44 sweeps).
  const std::uint64_t capped = d.diagnostics.unconverged_steps;
  EXPECT_LE(capped, d.diagnostics.solver_steps / 50)
      << capped << " of " << d.diagnostics.solver_steps << " solver steps at the cap";
  EXPECT_LT(sweeps / (settle + steps), 20.0);
  EXPECT_GT(d.diagnostics.subspace_steps, 0u);
}

TEST(Physics, StepsAllocateNothingOnceWarm) {
  // Three boxes pushed in a row (Gauss-Seidel sweeps and subspace steps both run).
  World w = ground_world(dynamic_options(), true);
  const Eigen::Vector3d size(0.0927, 0.1763, 0.0451);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(w.model
                    .add_box("box" + std::to_string(i), size, 0.5,
                             at(0.3 - i * (size.x() + 0.001), 0, size.z() / 2))
                    .is_ok());
  }
  FingertipSpec tip;
  ASSERT_TRUE(
      w.model.add_fingertip(tip, at(0.3 + size.x() / 2 + tip.radius + 1e-4, 0, 0.02)).is_ok());
  PhysicsData d(w.model);
  ASSERT_TRUE(set_command(w.model, d, HfvcCommand::velocity({-0.02, 0, 0})).is_ok());
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
  const long before = g_allocations.load();
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(d.diagnostics.subspace_steps, 0u);  // warmed up too
}

// --- rest, penetration, energy
// --------------------------------------------------------------------

TEST(Physics, RestingBodiesDoNotDrift) {
  World w = ground_world(PhysicsOptions{});
  ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
  int can;
  ASSERT_TRUE(w.model.add_cylinder("can", 0.034, 0.10, 0.35, at(0.3, 0, 0.05), &can).is_ok());
  PhysicsData d(w.model);
  const Eigen::Isometry3d box0 = d.X_WB[w.box], can0 = d.X_WB[can];
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
  EXPECT_LT((d.X_WB[w.box].translation() - box0.translation()).norm(), 1e-4);
  EXPECT_LT((d.X_WB[can].translation() - can0.translation()).norm(), 1e-4);
  EXPECT_LT(d.diagnostics.max_penetration, 1e-3);
}

TEST(Physics, DroppedBoxesNeverGainEnergyOrPenetrateMoreThanAMillimetre) {
  World w = ground_world(dynamic_options());
  ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.08), &w.box).is_ok());
  int top;
  const Eigen::Isometry3d tilted =
      at(0.01, 0, 0.2) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized());
  ASSERT_TRUE(w.model.add_box("top", {0.06, 0.06, 0.04}, 0.2, tilted, &top).is_ok());
  PhysicsData d(w.model);
  double e = mechanical_energy(w.model, d);
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(step(w.model, d).is_ok());
    const double e1 = mechanical_energy(w.model, d);
    EXPECT_LE(e1, e + 1e-6) << "step " << i;
    e = e1;
  }
  EXPECT_LT(d.diagnostics.max_penetration, 1e-3);
}

// --- determinism, bad input
// -----------------------------------------------------------------------

TEST(Physics, SameInputGivesBitIdenticalTrajectories) {
  const auto run = [] {
    World w = ground_world(dynamic_options(), true);
    EXPECT_TRUE(
        w.model.add_box("box", {0.09, 0.17, 0.045}, 0.5, at(0.2, 0, 0.0226), &w.box).is_ok());
    EXPECT_TRUE(w.model.add_fingertip(FingertipSpec{}, at(0.2 + 0.05, 0, 0.02)).is_ok());
    PhysicsData d(w.model);
    EXPECT_TRUE(set_command(w.model, d, HfvcCommand::velocity({-0.05, 0.01, 0})).is_ok());
    std::vector<double> trace;
    for (int i = 0; i < 300; ++i) {
      EXPECT_TRUE(step(w.model, d).is_ok());
      for (int k = 0; k < 3; ++k) trace.push_back(d.X_WB[w.box].translation()[k]);
      trace.push_back(d.X_WB[w.box].linear()(0, 1));
    }
    return trace;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
}

// --- mesh bodies and the arm ---------------------------------------------------------------------

TEST(Physics, MeshBodyHasTheClosedFormMassPropertiesOfItsShape) {
  // A box mesh whose vertices sit off the object origin: the centre of mass moves with them.
  const Eigen::Vector3d size(0.10, 0.06, 0.04), offset(0.01, -0.02, 0.005);
  TriangleMesh mesh = make_box_mesh(size);
  for (auto& v : mesh.vertices) v += offset.cast<float>();
  PhysicsModel m;
  int body;
  const Eigen::Isometry3d X_WO =
      at(0.3, 0.1, 0.2) * Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized());
  ASSERT_TRUE(m.add_mesh("mesh_box", mesh, 0.4, X_WO, &body).is_ok());
  const Eigen::Vector3d q = size.cwiseProduct(size);
  const Eigen::Vector3d I = Eigen::Vector3d(q.y() + q.z(), q.x() + q.z(), q.x() + q.y()) * 0.4 / 12;
  const RigidBody& b = m.bodies()[body];
  EXPECT_LT((b.inertia_B - Eigen::Matrix3d(I.asDiagonal())).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((b.X_WB_initial.translation() - X_WO * offset).norm(), 1e-6);
  // It rests on the floor like the box it is.
  World w = ground_world(PhysicsOptions{});
  ASSERT_TRUE(w.model.add_mesh("mesh_box", mesh, 0.4, at(0, 0, 0.02 - offset.z()), &w.box).is_ok());
  PhysicsData d(w.model);
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(step(w.model, d).is_ok());
  EXPECT_EQ(d.contacts.size(), 4u);
  EXPECT_NEAR(d.X_WO(w.model, w.box).translation().z(), 0.02 - offset.z(), 1e-4);
}

TEST(Physics, ArmFollowsTheFingertipAndItsTorquesAreJacobianTransposeTimesTheWrench) {
  Scene scene;
  scene.shelf.variant = ShelfVariant::kBackWall;
  scene.robot.urdf = "panda.urdf";
  scene.robot.q = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  SceneObject o;
  o.name = "sugar_box";
  o.dimensions = {0.0927, 0.1763, 0.0451};
  o.mass = 0.514;
  o.X_WO = X_WS * Eigen::Translation3d(0.0, 0.10, o.dimensions.z() / 2);
  scene.objects.push_back(o);
  FingertipSpec tip;
  Eigen::Isometry3d X_WF =
      X_WS * Eigen::Translation3d(0.0, 0.10 - 0.0882 - tip.radius - 1e-3, 0.02);
  X_WF.linear() =
      X_WS.linear() * Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  PhysicsOptions options;
  options.inertia = true;
  PhysicsModel m;
  ASSERT_TRUE(build_physics_model(scene, options, &tip, X_WF, m).is_ok());
  ASSERT_NE(m.arm(), nullptr);
  PhysicsData d(m);
  ASSERT_TRUE(set_command(m, d, HfvcCommand::velocity(X_WS.linear() * Eigen::Vector3d(0, 0.02, 0)))
                  .is_ok());
  for (int i = 0; i < 60; ++i) ASSERT_TRUE(step(m, d).is_ok());
  EXPECT_EQ(d.diagnostics.ik_failures, 0u);
  EXPECT_GT(d.applied_wrench_W.head<3>().norm(), 0.5);  // it is pushing the box
  // The tip is where the fingertip is.
  RobotData rd(*m.arm());
  rd.X_WBase = m.arm_base();
  forward_kinematics(*m.arm(), rd, d.q);
  EXPECT_LT((rd.X_WTip.translation() - d.X_WB[m.fingertip()].translation()).norm(), 2e-4);
  // τ = Jᵀw with J by central differences of the forward kinematics (virtual work).
  const int nq = m.arm()->nq;
  Eigen::VectorXd tau_fd(nq);
  for (int k = 0; k < nq; ++k) {
    const double e = 1e-6;
    Eigen::VectorXd qp = d.q, qm = d.q;
    qp[k] += e, qm[k] -= e;
    forward_kinematics(*m.arm(), rd, qp);
    const Eigen::Isometry3d Xp = rd.X_WTip;
    forward_kinematics(*m.arm(), rd, qm);
    const Eigen::Isometry3d Xm = rd.X_WTip;
    const Eigen::Vector3d v = (Xp.translation() - Xm.translation()) / (2 * e);
    const Eigen::Vector3d w = rotation_log(Xp.linear() * Xm.linear().transpose()) / (2 * e);
    tau_fd[k] = v.dot(d.applied_wrench_W.head<3>()) + w.dot(d.applied_wrench_W.tail<3>());
  }
  EXPECT_LT((tau_fd - d.tau).cwiseAbs().maxCoeff(), 1e-5 * (1 + d.tau.cwiseAbs().maxCoeff()));
}

// A bad state is an error, never a crash, and a failed step changes nothing.
TEST(Physics, BadStateIsAnErrorAndAFailedStepChangesNothing) {
  World w = ground_world(PhysicsOptions{});
  ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
  PhysicsData good(w.model);
  ASSERT_TRUE(step(w.model, good).is_ok());

  // A non-finite pose: the public collide() finds no contacts (it used to read faces[-1]) and
  // the step refuses the state.
  std::vector<ContactPoint> points;
  const Eigen::Isometry3d nan_pose = at(std::nan(""), 0, 0.025);
  const Shape& box_shape = w.model.geometries()[w.model.bodies()[w.box].geometry].shape;
  const Shape& ground_shape = w.model.geometries()[w.model.bodies()[w.ground].geometry].shape;
  EXPECT_EQ(collide(box_shape, nan_pose, ground_shape, at(0, 0, -0.05), 0.01, points), 0);
  EXPECT_TRUE(points.empty());
  PhysicsData d = good;
  d.X_WB[w.box] = nan_pose;
  EXPECT_EQ(step(w.model, d).message(),
            "physics step: body 'box' has a non-finite pose or velocity");

  // A scaled rotation, a velocity past the bound.
  d = good;
  d.X_WB[w.box].linear() *= 2.0;
  EXPECT_EQ(step(w.model, d).message(),
            "physics step: body 'box' has a rotation that is not proper");
  d = good;
  d.V_WB[w.box][0] = 1e160;
  EXPECT_EQ(step(w.model, d).message(),
            "physics step: body 'box' moves faster than 1e4 m/s or rad/s");

  // Data made for another model.
  World other = ground_world(PhysicsOptions{});
  PhysicsData foreign(other.model);
  EXPECT_EQ(step(w.model, foreign).message(),
            "physics step: the data has 0 bodies, the model 1 (data made from another model?)");

  // A force the solver cannot integrate (1e300 N for one step, several substeps): the step fails
  // and the state is the one before its first substep, not its last good one.
  PhysicsOptions substeps;
  substeps.substeps = 4;
  World s = ground_world(substeps);
  ASSERT_TRUE(s.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &s.box).is_ok());
  PhysicsData e(s.model);
  ASSERT_TRUE(step(s.model, e).is_ok());
  const PhysicsData before = e;
  e.external_wrench_W[s.box][0] = 1e300;
  const logs::Status failed = step(s.model, e);
  EXPECT_FALSE(failed.is_ok());
  EXPECT_NE(failed.message().find("the state is unchanged"), std::string::npos) << failed.message();
  EXPECT_EQ(e.time, before.time);
  EXPECT_EQ(e.X_WB[s.box].matrix(), before.X_WB[s.box].matrix());
  EXPECT_EQ(e.V_WB[s.box], before.V_WB[s.box]);
  // And stepping on from there works once the force is gone.
  e.external_wrench_W[s.box].setZero();
  EXPECT_TRUE(step(s.model, e).is_ok());
}

// Options and bodies outside what the solver is built for are refused with the reason: zero
// iterations (a box fell through the floor with no unconverged step counted), negative friction
// (silently frictionless), negative margins or compliance, scaled or reflected rotations, masses
// of 1e-300 kg (every step then failed).
TEST(Physics, OptionsAndBodiesOutsideTheSolversRangeAreRefused) {
  const auto refused = [](PhysicsOptions o, const std::string& why) {
    World w = ground_world(o);
    ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
    PhysicsData d(w.model);
    EXPECT_EQ(step(w.model, d).message(), "physics options: " + why);
    EXPECT_EQ(d.time, 0.0);
  };
  PhysicsOptions o;
  o.max_iterations = 0;
  refused(o, "max_iterations must be at least 1");
  o = PhysicsOptions{};
  o.friction.shelf_bottom = -0.5;
  refused(o, "friction coefficients must be finite and non-negative");
  o = PhysicsOptions{};
  o.contact_margin = -0.001;
  refused(o, "contact_margin must be finite and non-negative");
  o = PhysicsOptions{};
  o.normal_compliance = -1e-4;
  refused(o, "normal_compliance must be finite and non-negative");
  o = PhysicsOptions{};
  o.substeps = 0;
  refused(o, "substeps must be in 1..1000");
  EXPECT_TRUE(check_physics_options(PhysicsOptions{}).is_ok());

  World w = ground_world(PhysicsOptions{});
  Eigen::Isometry3d scaled = at(0, 0, 0.1);
  scaled.linear() *= 1.5;
  EXPECT_EQ(w.model.add_box("big", {0.1, 0.1, 0.05}, 0.5, scaled).message(),
            "big: pose is not finite or its rotation is not proper");
  Eigen::Isometry3d mirrored = at(0, 0, 0.1);
  mirrored.linear().col(0) *= -1.0;
  EXPECT_EQ(w.model.add_box("mirror", {0.1, 0.1, 0.05}, 0.5, mirrored).message(),
            "mirror: pose is not finite or its rotation is not proper");
  EXPECT_EQ(w.model.add_box("dust", {0.1, 0.1, 0.05}, 1e-300, at(0, 0, 0.1)).message(),
            "dust: mass must be within 1e-6 to 1e4 kg (got 0.000000)");
  EXPECT_EQ(w.model.add_box("anvil", {0.1, 0.1, 0.05}, 1e9, at(0, 0, 0.1)).message().substr(0, 38),
            "anvil: mass must be within 1e-6 to 1e4");
  EXPECT_TRUE(w.model.bodies().empty());
}

TEST(Physics, BadInputGetsAClearErrorAndLeavesTheStateAlone) {
  World w = ground_world(PhysicsOptions{});
  EXPECT_EQ(w.model.add_box("flat", {0.1, 0.0, 0.05}, 0.5, at(0, 0, 0.1)).message(),
            "flat: size[1] must be positive and finite (got 0.000000)");
  EXPECT_EQ(w.model.add_box("ghost", {0.1, 0.1, 0.05}, 0.0, at(0, 0, 0.1)).message(),
            "ghost: mass must be positive and finite (got 0.000000)");
  EXPECT_EQ(w.model.add_cylinder("can", std::nan(""), 0.1, 0.3, at(0, 0, 0.1)).message(),
            "can: radius must be positive and finite (got nan)");
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_EQ(w.model.add_mesh("sheet", flat, 0.1, at(0, 0, 0.1)).message(),
            "sheet: mesh has 3 distinct vertices; a convex body needs at least 4");
  ASSERT_TRUE(w.model.add_box("box", {0.1, 0.08, 0.05}, 0.5, at(0, 0, 0.025), &w.box).is_ok());
  PhysicsData no_tip(w.model);
  EXPECT_EQ(set_command(w.model, no_tip, HfvcCommand::velocity({0.01, 0, 0})).message(),
            "set_command: the world has no fingertip");
  ASSERT_TRUE(w.model.add_fingertip(FingertipSpec{}, at(-0.06, 0, 0.02)).is_ok());
  PhysicsData d(w.model);
  ASSERT_TRUE(step(w.model, d).is_ok());
  const PhysicsData before = d;
  HfvcCommand nan_command = HfvcCommand::velocity({std::nan(""), 0, 0});
  EXPECT_EQ(set_command(w.model, d, nan_command).message(),
            "set_command: the command has non-finite entries");
  HfvcCommand skew = HfvcCommand::velocity({0.01, 0, 0});
  skew.T(0, 1) = 0.5;
  EXPECT_EQ(set_command(w.model, d, skew).message().substr(0, 42),
            "set_command: rows of T are not orthonormal");
  HfvcCommand bad_n = HfvcCommand::velocity({0.01, 0, 0});
  bad_n.n_velocity = 7;
  EXPECT_EQ(set_command(w.model, d, bad_n).message(),
            "set_command: n_velocity must be in 0..6 (got 7)");
  d.external_wrench_W[w.box][2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(step(w.model, d).message(), "external wrench on body 'box' is not finite");
  EXPECT_EQ(d.X_WB[w.box].matrix(), before.X_WB[w.box].matrix());
  EXPECT_EQ(d.command.eta, before.command.eta);
}

}  // namespace
}  // namespace pivot::sim
