// Perception with a reused PerceptionWorkspace: steady-state calls allocate nothing (global
// operator new is replaced in this binary to count), give the same answer as a fresh workspace,
// and the depth-image path (TSDF fusion of the simulator's camera images, then perception) recovers
// the scene's ground truth.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "alloc_counter.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"

namespace pivot {
namespace {

struct Captured {
  sim::Scene scene;
  sim::SceneCapture capture;
};

Captured capture(std::uint64_t seed, bool robot = true) {
  Captured c;
  sim::SamplerOptions o;
  o.with_robot = robot;
  EXPECT_TRUE(sim::sample_scene(seed, o, c.scene).is_ok());
  EXPECT_TRUE(sim::capture_scene(c.scene, {}, c.capture).is_ok());
  return c;
}

TEST(PerceptionWorkspace, AllocationCounterSeesAllocations) {
  const long before = g_allocations.load();
  std::vector<int>* v = new std::vector<int>(100);
  delete v;
  EXPECT_EQ(g_allocations.load() - before, 2);  // the vector object and its buffer
}

TEST(PerceptionWorkspace, SteadyStatePerceiveAllocatesNothing) {
  const Captured a = capture(1000), b = capture(1001);
  const std::vector<Eigen::Vector3f>&pa = a.capture.fused.positions,
        &pb = b.capture.fused.positions;
  PerceptionWorkspace workspace;
  PerceptionResult result;
  // Warm-up on both scenes (the buffers grow to the larger one).
  ASSERT_TRUE(perceive(pa, {}, workspace, result).is_ok());
  ASSERT_TRUE(perceive(pb, {}, workspace, result).is_ok());
  for (int round = 0; round < 3; ++round) {
    const long before = g_allocations.load();
    const logs::Status sa = perceive(pa, {}, workspace, result);
    const long after_a = g_allocations.load();
    ASSERT_TRUE(sa.is_ok()) << sa.message();
    ASSERT_TRUE(result.diagnostics.warnings.empty());
    const logs::Status sb = perceive(pb, {}, workspace, result);
    const long after_b = g_allocations.load();
    ASSERT_TRUE(sb.is_ok()) << sb.message();
    EXPECT_EQ(after_a - before, 0) << "round " << round << ", scene a";
    EXPECT_EQ(after_b - after_a, 0) << "round " << round << ", scene b";
  }
  // Without a workspace the same call allocates (the counter is live).
  PerceptionResult fresh;
  const long before = g_allocations.load();
  ASSERT_TRUE(perceive(pa, {}, fresh).is_ok());
  EXPECT_GT(g_allocations.load() - before, 10);
}

TEST(PerceptionWorkspace, ReusedWorkspaceGivesTheFreshAnswer) {
  const Captured a = capture(1002), b = capture(1003);
  PerceptionWorkspace workspace;
  PerceptionResult reused, fresh;
  ASSERT_TRUE(perceive(b.capture.fused.positions, {}, workspace, reused).is_ok());
  ASSERT_TRUE(perceive(a.capture.fused.positions, {}, workspace, reused).is_ok());
  ASSERT_TRUE(perceive(a.capture.fused.positions, {}, fresh).is_ok());
  EXPECT_EQ(reused.object.type, fresh.object.type);
  EXPECT_EQ(reused.object.dimensions, fresh.object.dimensions);
  EXPECT_TRUE(reused.object.X_WO.isApprox(fresh.object.X_WO, 0.0));
  EXPECT_EQ(reused.object_indices, fresh.object_indices);
  EXPECT_EQ(reused.planes.size(), fresh.planes.size());
  EXPECT_EQ(reused.contacts.size(), fresh.contacts.size());
  EXPECT_EQ(reused.diagnostics.cluster_sizes, fresh.diagnostics.cluster_sizes);
}

// The simulator's three depth images (noise on) with their camera poses, fused by TSDF.
std::vector<DepthFrame> frames_of(const Captured& c) {
  std::vector<DepthFrame> frames;
  for (std::size_t i = 0; i < c.scene.cameras.size(); ++i) {
    const sim::Camera& cam = c.scene.cameras[i];
    const sim::CameraIntrinsics& k = cam.intrinsics;
    frames.push_back(DepthFrame{PinholeIntrinsics{k.width, k.height, k.fx, k.fy, k.cx, k.cy},
                                c.capture.depth[i].depth, cam.X_WCam});
  }
  return frames;
}

TEST(PerceptionWorkspace, DepthImagesFusedThenPerceivedMatchTruth) {
  int right = 0, tried = 0;
  PerceptionWorkspace workspace;
  PerceptionResult result;
  for (std::uint64_t seed : {1000, 1001, 1002, 1003, 1004, 1005}) {
    const Captured c = capture(seed, /*robot=*/false);
    const std::vector<DepthFrame> frames = frames_of(c);
    TsdfOptions fusion;  // bounds from the frames: without the robot only the shelf is seen
    const logs::Status s = perceive_depth(frames, fusion, {}, workspace, result);
    ASSERT_TRUE(s.is_ok()) << "seed " << seed << ": " << s.message();
    ++tried;
    const PrimitiveError e =
        compare_primitives(result.object, sim::true_primitive(c.scene.objects[0]));
    std::printf("seed %d: shape %d pos %.1f mm rot %.2f deg dim %.1f mm, %zu fused points\n",
                static_cast<int>(seed), e.type_matches, e.position_error * 1e3,
                e.rotation_error * 180 / M_PI, e.max_dimension_error * 1e3,
                workspace.fused_points_W.size());
    if (!e.type_matches) continue;
    ++right;
    EXPECT_LT(e.position_error, 0.006) << "seed " << seed;
    EXPECT_LT(e.rotation_error, 6 * M_PI / 180) << "seed " << seed;
    EXPECT_LT(e.max_dimension_error, 0.010) << "seed " << seed;
    // Every fused point is object, environment or a dropped flying pixel.
    EXPECT_EQ(result.object_indices.size() + result.environment_indices.size() +
                  static_cast<std::size_t>(result.diagnostics.sparse_points),
              workspace.fused_points_W.size());
  }
  EXPECT_GE(right, tried - 1);
}

TEST(PerceptionWorkspace, SteadyStatePerceiveDepthAllocatesNothing) {
  const Captured c = capture(1004, /*robot=*/false);
  const std::vector<DepthFrame> frames = frames_of(c);
  PerceptionWorkspace workspace;
  PerceptionResult result;
  // Without the flying-pixel filter, whose OpenCV calls allocate (tsdf.hpp says so).
  TsdfOptions fusion;
  fusion.remove_depth_edges = false;
  ASSERT_TRUE(perceive_depth(frames, fusion, {}, workspace, result).is_ok());
  const long before = g_allocations.load();
  const logs::Status s = perceive_depth(frames, fusion, {}, workspace, result);
  EXPECT_EQ(g_allocations.load() - before, 0);
  ASSERT_TRUE(s.is_ok()) << s.message();
}

TEST(PerceptionWorkspace, DepthInputErrorsNameTheFrame) {
  const Captured c = capture(1005, /*robot=*/false);
  std::vector<DepthFrame> frames = frames_of(c);
  PerceptionWorkspace workspace;
  PerceptionResult result;
  frames[2].depth = frames[2].depth.subspan(1);
  const logs::Status s = perceive_depth(frames, {}, {}, workspace, result);
  ASSERT_FALSE(s.is_ok());
  EXPECT_EQ(
      s.message().rfind("fusing depth images: depth frame 2: depth image has 76799 pixels", 0), 0u)
      << s.message();
  EXPECT_EQ(perceive_depth({}, {}, {}, workspace, result).message(),
            "fusing depth images: no depth frames to fuse");
}

}  // namespace
}  // namespace pivot
