// Tests of the URDF robot model against independent truth: the Panda's modified-DH table multiplied
// out here, analytic planar kinematics, finite differences of forward kinematics, and an allocation
// counter around the hot loops.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "pivot/sim/robot.hpp"

#ifndef PIVOT_SIM_DATA_DIR
#error "PIVOT_SIM_DATA_DIR must name the folder holding panda.urdf"
#endif

// ---------------------------------------------------------------------------------------------
// Allocation counting: every global operator new, and (glibc without sanitizers) every malloc,
// which also catches Eigen's own heap use.

namespace {
std::atomic<long> g_news{0};
std::atomic<long> g_mallocs{0};
}  // namespace

void* operator new(std::size_t n) {
  ++g_news;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  ++g_news;
  const std::size_t align = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(align, (n + align - 1) / align * align)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return ::operator new(n, a); }
// Out of line so that GCC does not pair an inlined free() with operator new and warn.
namespace {
[[gnu::noinline]] void release(void* p) noexcept { std::free(p); }
}  // namespace
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release(p); }

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define PIVOT_TEST_NO_MALLOC_HOOK 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || !defined(__GLIBC__)
#define PIVOT_TEST_NO_MALLOC_HOOK 1
#endif

#ifndef PIVOT_TEST_NO_MALLOC_HOOK
// glibc lets a program provide malloc; these count and forward to glibc's own allocator.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) noexcept {
  ++g_mallocs;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  ++g_mallocs;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  ++g_mallocs;
  return __libc_realloc(p, n);
}
}
#endif

namespace pivot::sim {
namespace {

const std::string kPandaUrdf = std::string(PIVOT_SIM_DATA_DIR) + "/panda.urdf";
constexpr double kPi = M_PI;

// ---------------------------------------------------------------------------------------------
// The Panda from its published modified-DH table (Craig): T_{i-1,i} = Rot_x(alpha) Trans_x(a)
// Rot_z(theta) Trans_z(d), multiplied out here as 4x4 matrices.

struct DhRow {
  double a, d, alpha;
};
const DhRow kPandaDh[8] = {{0, 0.333, 0},
                           {0, 0, -kPi / 2},
                           {0, 0.316, kPi / 2},
                           {0.0825, 0, kPi / 2},
                           {-0.0825, 0.384, -kPi / 2},
                           {0, 0, kPi / 2},
                           {0.088, 0, kPi / 2},
                           {0, 0.107, 0}};
const double kPandaLower[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
const double kPandaUpper[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
const double kPandaVelocity[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
const double kPandaEffort[7] = {87, 87, 87, 87, 12, 12, 12};

Eigen::Matrix4d rot_x(double t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(1, 1) = std::cos(t), m(1, 2) = -std::sin(t), m(2, 1) = std::sin(t), m(2, 2) = std::cos(t);
  return m;
}
Eigen::Matrix4d rot_z(double t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = std::cos(t), m(0, 1) = -std::sin(t), m(1, 0) = std::sin(t), m(1, 1) = std::cos(t);
  return m;
}
Eigen::Matrix4d trans(double x, double y, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = x, m(1, 3) = y, m(2, 3) = z;
  return m;
}

// The flange pose of the Panda at q from the DH table alone.
Eigen::Matrix4d dh_flange(const Eigen::VectorXd& q) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 8; ++i) {
    const DhRow& r = kPandaDh[i];
    T = T * rot_x(r.alpha) * trans(r.a, 0, 0) * rot_z(i < 7 ? q[i] : 0.0) * trans(0, 0, r.d);
  }
  return T;
}

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd q(static_cast<Eigen::Index>(v.size()));
  std::copy(v.begin(), v.end(), q.data());
  return q;
}

const Eigen::VectorXd kReady = vec({0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4});

RobotModel load_panda(const std::string& tip) {
  RobotModel m;
  const Status s = load_robot_model(kPandaUrdf, "panda_link0", tip, m);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return m;
}

Eigen::VectorXd random_in_limits(const RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.nq);
  for (int i = 0; i < m.nq; ++i) {
    q[i] = std::uniform_real_distribution<double>(m.q_lower[i], m.q_upper[i])(rng);
  }
  return q;
}

double max_abs_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// ---------------------------------------------------------------------------------------------
// The Panda

TEST(RobotPanda, ModelMatchesPublishedTable) {
  const RobotModel m = load_panda("panda_link8");
  ASSERT_EQ(m.nq, 7);
  EXPECT_EQ(m.name, "panda");
  EXPECT_EQ(m.links[0].name, "panda_link0");
  EXPECT_EQ(m.links[m.tip_link].name, "panda_link8");
  for (int i = 0; i < 7; ++i) {
    const RobotJoint& j = m.joints[m.joint_of_q[i]];
    EXPECT_EQ(j.name, "panda_joint" + std::to_string(i + 1));
    EXPECT_EQ(j.type, JointType::kRevolute);
    EXPECT_EQ(j.limits.lower, kPandaLower[i]);
    EXPECT_EQ(j.limits.upper, kPandaUpper[i]);
    EXPECT_EQ(j.limits.velocity, kPandaVelocity[i]);
    EXPECT_EQ(j.limits.effort, kPandaEffort[i]);
    EXPECT_EQ(m.q_lower[i], kPandaLower[i]);
    EXPECT_EQ(m.q_upper[i], kPandaUpper[i]);
  }
  // The hand, its TCP and the fingertip hang off the flange by fixed joints.
  EXPECT_GE(m.link_index("panda_hand"), m.num_chain_links);
  EXPECT_GE(m.link_index("panda_hand_tcp"), m.num_chain_links);
  EXPECT_GE(m.link_index("panda_fingertip"), m.num_chain_links);
}

TEST(RobotPanda, ForwardKinematicsMatchesDhTable) {
  const RobotModel m = load_panda("panda_link8");
  RobotData d(m);
  const Eigen::VectorXd configs[3] = {Eigen::VectorXd::Zero(7), kReady,
                                      vec({0.3, -0.5, 0.7, -2.0, -0.4, 1.8, -1.1})};
  for (const auto& q : configs) {
    forward_kinematics(m, d, q);
    const Eigen::Matrix4d expected = dh_flange(q);
    EXPECT_LT(max_abs_diff(d.X_WTip.matrix(), expected), 1e-9) << "q = " << q.transpose();
    EXPECT_LT(max_abs_diff(d.X_WL[m.tip_link].matrix(), expected), 1e-9);
  }
  // The ready pose: flange straight down, about 0.307 m ahead of the base, 0.59 m up.
  forward_kinematics(m, d, kReady);
  EXPECT_NEAR(d.X_WTip.translation().x(), 0.30689, 1e-4);
  EXPECT_NEAR(d.X_WTip.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(d.X_WTip.translation().z(), 0.59028, 1e-4);
  EXPECT_NEAR(d.X_WTip.linear()(2, 2), -1.0, 1e-9);
}

TEST(RobotPanda, HandFramesSitOnTheFlange) {
  const RobotModel m = load_panda("panda_link8");
  RobotData d(m);
  forward_kinematics(m, d, kReady);
  const Eigen::Matrix4d flange = dh_flange(kReady);
  const Eigen::Matrix4d fingertip = flange * trans(0, 0, 0.07);
  const Eigen::Matrix4d tcp = flange * rot_z(-kPi / 4) * trans(0, 0, 0.1034);
  EXPECT_LT(max_abs_diff(d.X_WL[m.link_index("panda_fingertip")].matrix(), fingertip), 1e-9);
  EXPECT_LT(max_abs_diff(d.X_WL[m.link_index("panda_hand_tcp")].matrix(), tcp), 1e-9);

  // The same frame as the tip of its own chain.
  const RobotModel mf = load_panda("panda_fingertip");
  RobotData df(mf);
  forward_kinematics(mf, df, kReady);
  EXPECT_LT(max_abs_diff(df.X_WTip.matrix(), fingertip), 1e-9);
}

TEST(RobotPanda, BaseCanStandAnywhere) {
  const RobotModel m = load_panda("panda_link8");
  RobotData d(m);
  d.X_WBase =
      Eigen::Translation3d(0.4, -0.2, 0.1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  forward_kinematics(m, d, kReady);
  EXPECT_LT(max_abs_diff(d.X_WTip.matrix(), d.X_WBase.matrix() * dh_flange(kReady)), 1e-9);
}

// Central differences of FK: linear rows from positions, angular rows from the log of
// R(q + h) R(q - h)^T (Eigen's AngleAxis, independent of the code under test).
void expect_jacobian_matches_fd(const RobotModel& m, const Eigen::VectorXd& q) {
  RobotData d(m);
  forward_kinematics(m, d, q);
  compute_tip_jacobian(m, d);
  const double h = 1e-5;
  Eigen::Matrix<double, 6, Eigen::Dynamic> fd(6, m.nq);
  for (int i = 0; i < m.nq; ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    forward_kinematics(m, d, qp);
    const Eigen::Isometry3d Xp = d.X_WTip;
    forward_kinematics(m, d, qm);
    const Eigen::Isometry3d Xm = d.X_WTip;
    const Eigen::AngleAxisd aa(Xp.linear() * Xm.linear().transpose());
    fd.col(i) << aa.axis() * aa.angle() / (2 * h), (Xp.translation() - Xm.translation()) / (2 * h);
  }
  EXPECT_LT((fd - d.J_WTip).cwiseAbs().maxCoeff(), 1e-6) << "q = " << q.transpose();
}

TEST(RobotPanda, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  for (const char* tip : {"panda_link8", "panda_fingertip", "panda_link4"}) {
    const RobotModel m = load_panda(tip);
    for (int k = 0; k < 25; ++k) expect_jacobian_matches_fd(m, random_in_limits(m, rng));
  }
}

TEST(RobotPanda, InverseKinematicsReachesRandomPoses) {
  const RobotModel m = load_panda("panda_fingertip");
  RobotData d(m);
  std::mt19937 rng(2024);
  const int kPoses = 200;
  int successes = 0, iterations = 0, restarts = 0, worst_restarts = 0;
  double seconds = 0, worst_pos = 0, worst_rot = 0;
  Eigen::VectorXd q_out(m.nq);
  for (int k = 0; k < kPoses; ++k) {
    const Eigen::VectorXd q_true = random_in_limits(m, rng);
    forward_kinematics(m, d, q_true);
    const Eigen::Isometry3d target = d.X_WTip;

    IkOptions opt;
    opt.seed = static_cast<std::uint32_t>(k + 1);
    const auto t0 = std::chrono::steady_clock::now();
    const IkResult r = solve_ik(m, d, target, kReady, q_out, opt);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    iterations += r.iterations;
    restarts += r.restarts;
    worst_restarts = std::max(worst_restarts, r.restarts);

    // Judge the answer independently of the solver's own report.
    forward_kinematics(m, d, q_out);
    const double pos = (d.X_WTip.translation() - target.translation()).norm();
    const double rot = Eigen::AngleAxisd(target.linear().transpose() * d.X_WTip.linear()).angle();
    const bool in_limits =
        (q_out.array() >= m.q_lower.array()).all() && (q_out.array() <= m.q_upper.array()).all();
    EXPECT_TRUE(in_limits) << "pose " << k << ": q = " << q_out.transpose();
    EXPECT_EQ(r.converged,
              pos <= opt.position_tolerance + 1e-12 && rot <= opt.orientation_tolerance + 1e-12);
    if (r.converged && pos < 1e-3 && rot < 0.5 * kPi / 180 && in_limits) ++successes;
    worst_pos = std::max(worst_pos, pos);
    worst_rot = std::max(worst_rot, rot);
  }
  std::printf(
      "IK: %d/%d poses within 1 mm and 0.5 deg; %.1f us per solve, %.1f iterations and "
      "%.2f restarts per solve (most restarts %d); worst error %.2e m, %.2e rad\n",
      successes, kPoses, 1e6 * seconds / kPoses, double(iterations) / kPoses,
      double(restarts) / kPoses, worst_restarts, worst_pos, worst_rot);
  EXPECT_EQ(successes, kPoses);
}

TEST(RobotPanda, InverseKinematicsReportsAnUnreachablePose) {
  const RobotModel m = load_panda("panda_fingertip");
  RobotData d(m);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 2.0, 0, 0.5;
  IkOptions opt;
  opt.max_restarts = 3;
  Eigen::VectorXd q;
  const IkResult r = solve_ik(m, d, far, kReady, q, opt);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.restarts, 3);
  EXPECT_GT(r.position_error, 0.9);
  EXPECT_TRUE((q.array() >= m.q_lower.array()).all() && (q.array() <= m.q_upper.array()).all());
}

TEST(RobotPanda, InverseKinematicsRefusesNonFiniteInput) {
  const RobotModel m = load_panda("panda_fingertip");
  RobotData d(m);
  Eigen::Isometry3d target = d.X_WTip;
  target.translation().x() = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd q;
  IkResult r = solve_ik(m, d, target, kReady, q);
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(std::isnan(r.position_error));
  EXPECT_TRUE(q.allFinite());
  // A NaN in the seed is replaced; the solve still succeeds.
  forward_kinematics(m, d, kReady);
  target = d.X_WTip;
  Eigen::VectorXd seed = kReady;
  seed[2] = std::numeric_limits<double>::quiet_NaN();
  r = solve_ik(m, d, target, seed, q);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(q.allFinite());
}

TEST(RobotPanda, HotLoopsAllocateNothing) {
  const RobotModel m = load_panda("panda_fingertip");
  RobotData d(m);
  std::mt19937 rng(3);
  std::vector<Eigen::VectorXd> qs;
  for (int k = 0; k < 1000; ++k) qs.push_back(random_in_limits(m, rng));
  Eigen::VectorXd q_out(m.nq);
  Eigen::Isometry3d target = d.X_WTip;
  double sink = 0;

  const long news0 = g_news, mallocs0 = g_mallocs;
  for (const auto& q : qs) {
    forward_kinematics(m, d, q);
    compute_tip_jacobian(m, d);
    sink += d.J_WTip(3, 0) + d.X_WTip.translation().z();
  }
  const long fk_news = g_news - news0, fk_mallocs = g_mallocs - mallocs0;
  for (int k = 0; k < 20; ++k) {
    forward_kinematics(m, d, qs[k]);
    target = d.X_WTip;
    sink += solve_ik(m, d, target, kReady, q_out).position_error;
  }
  const long ik_news = g_news - news0 - fk_news, ik_mallocs = g_mallocs - mallocs0 - fk_mallocs;

  // The counters do see heap use: a vector and an Eigen matrix allocated on purpose.
  const long news1 = g_news;
  [[maybe_unused]] const long mallocs1 = g_mallocs;
  std::vector<int> control(100, 1);
  Eigen::MatrixXd control_matrix = Eigen::MatrixXd::Ones(20, 20);
  sink += control[7] + control_matrix.sum();
  EXPECT_GT(g_news - news1, 0);
#ifndef PIVOT_TEST_NO_MALLOC_HOOK
  EXPECT_GE(g_mallocs - mallocs1, 2);
#endif

  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(fk_news, 0) << "operator new calls in 1000 FK + Jacobian calls";
  EXPECT_EQ(fk_mallocs, 0) << "malloc calls in 1000 FK + Jacobian calls";
  EXPECT_EQ(ik_news, 0) << "operator new calls in 20 IK solves";
  EXPECT_EQ(ik_mallocs, 0) << "malloc calls in 20 IK solves";
#ifdef PIVOT_TEST_NO_MALLOC_HOOK
  std::printf("malloc counting is off in this build (sanitizer or not glibc)\n");
#endif
}

TEST(RobotPanda, CollisionBodiesArePlacedLinks) {
  const RobotModel m = load_panda("panda_fingertip");
  RobotData d(m);
  forward_kinematics(m, d, kReady);
  const std::vector<Body> bodies = collision_bodies(m, d);
  std::vector<std::string> names;
  for (const Body& b : bodies) {
    names.push_back(b.name);
    EXPECT_EQ(b.label, Label::kRobot);
    const int l = m.link_index(b.name);
    ASSERT_GE(l, 0);
    EXPECT_TRUE(b.X_WB.isApprox(d.X_WL[l]));
    EXPECT_FALSE(b.mesh.triangles.empty());
  }
  const std::vector<std::string> expected = {"panda_link0", "panda_link1", "panda_link2",
                                             "panda_link3", "panda_link4", "panda_link5",
                                             "panda_link6", "panda_link7", "panda_hand"};
  EXPECT_EQ(names, expected);

  // A URDF cylinder is a capsule: panda_link1's (r 0.06, L 0.17 at z -0.115) spans z -0.26 .. 0.03.
  const RobotLink& link1 = m.links[m.link_index("panda_link1")];
  ASSERT_EQ(link1.collisions.size(), 1u);
  EXPECT_EQ(link1.collisions[0].kind, ShapeKind::kCapsule);
  EXPECT_DOUBLE_EQ(link1.collisions[0].radius, 0.06);
  EXPECT_DOUBLE_EQ(link1.collisions[0].length, 0.17);
  Eigen::Vector3d lo, hi;
  mesh_bounds(link1.collision_mesh, lo, hi);
  EXPECT_NEAR(lo.z(), -0.26, 1e-5);
  EXPECT_NEAR(hi.z(), 0.03, 1e-5);

  // The ready pose's robot stands on the floor (z >= 0) and within 1.2 m of the base.
  for (const Body& b : bodies) {
    for (const auto& v : b.mesh.vertices) {
      const Eigen::Vector3d p_W = b.X_WB * v.cast<double>();
      EXPECT_GE(p_W.z(), -1e-6) << b.name;
      EXPECT_LT(p_W.norm(), 1.2) << b.name;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Other chains: the code is not Panda-specific.

std::string planar_urdf(const std::string& extra_joint_attributes = "") {
  return R"(<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <link name="upper"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="lower"/>
  <link name="tip"/>
  <joint name="shoulder" type="revolute" )" +
         extra_joint_attributes + R"(>
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="10"/>
  </joint>
  <joint name="hand" type="fixed">
    <parent link="lower"/><child link="tip"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>)";
}

TEST(RobotGeneric, PlanarTwoLinkMatchesAnalyticKinematics) {
  RobotModel m;
  const Status s = load_robot_model_from_string(planar_urdf(), "base", "tip", m);
  ASSERT_TRUE(s.is_ok()) << s.message();
  ASSERT_EQ(m.nq, 2);
  RobotData d(m);
  const double l1 = 0.5, l2 = 0.3;
  for (const auto& q : {vec({0, 0}), vec({0.4, -1.1}), vec({-2.5, 2.9}), vec({1.3, 0.2})}) {
    forward_kinematics(m, d, q);
    const double c1 = std::cos(q[0]), s1 = std::sin(q[0]);
    const double c12 = std::cos(q[0] + q[1]), s12 = std::sin(q[0] + q[1]);
    EXPECT_NEAR(d.X_WTip.translation().x(), l1 * c1 + l2 * c12, 1e-12);
    EXPECT_NEAR(d.X_WTip.translation().y(), l1 * s1 + l2 * s12, 1e-12);
    EXPECT_NEAR(d.X_WTip.translation().z(), 0.0, 1e-12);
    EXPECT_TRUE(d.X_WTip.linear().isApprox(
        Eigen::AngleAxisd(q[0] + q[1], Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-12));

    compute_tip_jacobian(m, d);
    Eigen::Matrix<double, 6, 2> J;
    J << 0, 0, 0, 0, 1, 1, -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12, 0, 0;
    EXPECT_LT((d.J_WTip - J).cwiseAbs().maxCoeff(), 1e-12);
  }
  // One collision shape (a sphere) on the upper link; the IK reaches a point pose of the arm.
  EXPECT_EQ(collision_bodies(m, d).size(), 1u);
  forward_kinematics(m, d, vec({0.7, -0.9}));
  const Eigen::Isometry3d target = d.X_WTip;
  Eigen::VectorXd q;
  const IkResult r = solve_ik(m, d, target, vec({0, 0}), q);
  EXPECT_TRUE(r.converged);
  EXPECT_LT((d.X_WTip.translation() - target.translation()).norm(), 1e-4);
}

TEST(RobotGeneric, PrismaticAndContinuousJoints) {
  const std::string urdf = R"(<robot name="slider">
    <link name="rail"/><link name="cart"/><link name="wheel"/>
    <joint name="slide" type="prismatic"><parent link="rail"/><child link="cart"/>
      <origin xyz="0 0 0.2" rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/>
      <limit lower="-0.5" upper="0.5" velocity="1" effort="100"/></joint>
    <joint name="spin" type="continuous"><parent link="cart"/><child link="wheel"/>
      <origin xyz="0.1 0 0"/><axis xyz="0 2 0"/></joint>
  </robot>)";
  RobotModel m;
  const Status s = load_robot_model_from_string(urdf, "rail", "wheel", m);
  ASSERT_TRUE(s.is_ok()) << s.message();
  ASSERT_EQ(m.nq, 2);
  EXPECT_EQ(m.joints[1].type, JointType::kContinuous);
  EXPECT_TRUE(std::isinf(m.q_upper[1]));
  EXPECT_DOUBLE_EQ(m.joints[1].axis_J.norm(), 1.0);
  RobotData d(m);
  forward_kinematics(m, d, vec({0.3, 0.8}));
  // The rail's x axis is turned onto world y: the cart slides along y, the wheel sits 0.1 further.
  EXPECT_LT((d.X_WTip.translation() - Eigen::Vector3d(0, 0.4, 0.2)).norm(), 1e-12);
  expect_jacobian_matches_fd(m, vec({0.3, 0.8}));
  expect_jacobian_matches_fd(m, vec({-0.2, -4.0}));
}

// ---------------------------------------------------------------------------------------------
// Bad input: each error names what was wrong.

std::string load_error(const std::string& urdf, const std::string& base = "base",
                       const std::string& tip = "tip") {
  RobotModel m;
  const Status s = load_robot_model_from_string(urdf, base, tip, m);
  EXPECT_FALSE(s.is_ok());
  return s.message();
}

TEST(RobotErrors, MalformedXml) {
  const std::string msg = load_error("<robot name='r'>\n  <link name='a'>\n</robot>");
  EXPECT_NE(msg.find("malformed XML at line"), std::string::npos) << msg;
}

TEST(RobotErrors, UnknownLinks) {
  std::string msg = load_error(planar_urdf(), "base", "finger");
  EXPECT_NE(msg.find("unknown tip link 'finger'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("lower"), std::string::npos) << msg;  // lists the links there are
  msg = load_error(planar_urdf(), "ground", "tip");
  EXPECT_NE(msg.find("unknown base link 'ground'"), std::string::npos) << msg;
}

TEST(RobotErrors, TipNotBelowBase) {
  const std::string msg = load_error(planar_urdf(), "lower", "upper");
  EXPECT_NE(msg.find("tip link 'upper' is not below base link 'lower'"), std::string::npos) << msg;
}

TEST(RobotErrors, NanOrigin) {
  std::string urdf = planar_urdf();
  urdf.replace(urdf.find("<origin xyz=\"0.5 0 0\"/>"), 23, "<origin xyz=\"nan 0 0\"/>");
  const std::string msg = load_error(urdf);
  EXPECT_NE(msg.find("urdfdom rejected the model"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[nan]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("joint [elbow]"), std::string::npos) << msg;
}

TEST(RobotErrors, FloatingJoint) {
  const std::string urdf = R"(<robot name="r"><link name="base"/><link name="tip"/>
    <joint name="free" type="floating"><parent link="base"/><child link="tip"/></joint></robot>)";
  const std::string msg = load_error(urdf);
  EXPECT_NE(msg.find("joint 'free' (parent 'base', child 'tip') is floating"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("only revolute, continuous, prismatic and fixed"), std::string::npos) << msg;
}

TEST(RobotErrors, BadAxisAndLimits) {
  std::string urdf = planar_urdf();
  urdf.replace(urdf.find("<axis xyz=\"0 0 1\"/>"), 19, "<axis xyz=\"0 0 0\"/>");
  std::string msg = load_error(urdf);
  EXPECT_NE(msg.find("joint 'shoulder': axis must be a finite, non-zero vector"), std::string::npos)
      << msg;
  urdf = planar_urdf();
  urdf.replace(urdf.find("lower=\"-3\" upper=\"3\""), 21, "lower=\"2\" upper=\"1\"");
  msg = load_error(urdf);
  EXPECT_NE(msg.find("joint 'shoulder': lower limit 2"), std::string::npos) << msg;
}

TEST(RobotErrors, MissingFileAndFileContext) {
  RobotModel m;
  Status s = load_robot_model("/nonexistent/robot.urdf", "base", "tip", m);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("cannot open URDF file '/nonexistent/robot.urdf'"), std::string::npos);
  s = load_robot_model(kPandaUrdf, "panda_link0", "panda_link9", m);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("panda.urdf: unknown tip link 'panda_link9'"), std::string::npos)
      << s.message();
}

// A cycle of joints (each link's parent chain loops), 100,000 nested elements, a device file and
// capsules of bad size: errors, not hangs, stack overflows or reads until memory runs out.
TEST(RobotErrors, CyclesDeepXmlDeviceFilesAndBadCapsules) {
  const std::string cycle = R"(<robot name="r"><link name="base"/><link name="a"/><link name="tip"/>
    <joint name="j1" type="fixed"><parent link="tip"/><child link="a"/></joint>
    <joint name="j2" type="fixed"><parent link="a"/><child link="tip"/></joint></robot>)";
  std::string msg = load_error(cycle);
  EXPECT_NE(msg.find("the joints form a cycle (through joint 'j"), std::string::npos) << msg;
  // A joint from a link to itself, and a link with two parent joints (found by the fuzzer: urdfdom
  // rejected them but leaked the links).
  EXPECT_EQ(load_error(R"(<robot name="r"><link name="base"/><link name="tip"/>
    <joint name="j" type="fixed"><parent link="tip"/><child link="tip"/></joint></robot>)"),
            "joint 'j' has link 'tip' as both parent and child");
  EXPECT_EQ(load_error(R"(<robot name="r"><link name="base"/><link name="a"/><link name="tip"/>
    <joint name="j1" type="fixed"><parent link="base"/><child link="tip"/></joint>
    <joint name="j2" type="fixed"><parent link="a"/><child link="tip"/></joint></robot>)"),
            "link 'tip' is the child of two joints, 'j1' and 'j2'");
  // A truncated UTF-8 sequence at the end made TinyXML read past the text (found by fuzz_urdf).
  EXPECT_EQ(load_error("<robot name=\"r\">\xe6\xe6"), "the URDF is not UTF-8 text (byte 16)");
  EXPECT_EQ(load_error(std::string("<robot name=\"r\">\0</robot>", 25)),
            "the URDF is not UTF-8 text (byte 16)");
  std::string deep = "<robot name='r'>";
  for (int i = 0; i < 100000; ++i) deep += "<a>";
  msg = load_error(deep);
  EXPECT_EQ(msg, "XML nests more than 256 elements deep at line 1");
  RobotModel m;
  EXPECT_EQ(load_robot_model("/dev/zero", "base", "tip", m).message(),
            "URDF file '/dev/zero' is not a regular file");
  // A negative radius is pivot's to refuse; a NaN one urdfdom drops with only a log line, which
  // pivot turns into the error.
  const std::pair<const char*, const char*> capsules[] = {
      {"-0.1", "link 'tip' collision 0: cylinder radius must be positive, length not negative"},
      {"nan", "urdfdom rejected the model: radius [nan] is not a valid float"}};
  for (const auto& [radius, want] : capsules) {
    std::string urdf = planar_urdf();
    const std::string link = "<link name=\"tip\"/>";
    urdf.replace(urdf.find(link), link.size(),
                 "<link name=\"tip\"><collision><geometry><cylinder radius=\"" +
                     std::string(radius) + "\" length=\"0.1\"/></geometry></collision></link>");
    msg = load_error(urdf);
    EXPECT_NE(msg.find(want), std::string::npos) << radius << ": " << msg;
  }
}

// ../shared/regressions/urdf: a joint cycle (it looped to 2.1 GB) and 100,000 nested elements.
TEST(RobotErrors, RegressionInputs) {
  const std::string dir = std::string(PIVOT_SHARED_DIR) + "/regressions/urdf/";
  RobotModel m;
  if (load_robot_model(dir + "cycle.urdf", "panda_link0", "panda_fingertip", m)
          .message()
          .find("cannot open") != std::string::npos)
    GTEST_SKIP() << "regression inputs not found at " << dir << " (a user's clone)";
  const Status cycle = load_robot_model(dir + "cycle.urdf", "panda_link0", "panda_fingertip", m);
  EXPECT_NE(cycle.message().find("the joints form a cycle (through joint"), std::string::npos)
      << cycle.message();
  const Status deep = load_robot_model(dir + "deep_xml.urdf", "panda_link0", "panda_fingertip", m);
  EXPECT_NE(deep.message().find("deep_xml.urdf: XML nests more than 256 elements deep at line"),
            std::string::npos)
      << deep.message();
}

}  // namespace
}  // namespace pivot::sim
