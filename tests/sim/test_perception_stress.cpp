// Perception on clouds that look like a real rig's (issue 21's stress set, sim::SensorStress and
// the scene's top board), against the simulator's ground truth: depth noise of 2.5 mm at 0.5 m,
// flying pixels at 35 % of edge pixels, a world frame tilted 2°, a top board, a raw (unreduced)
// cloud, a stray point below the floor; and the flying-pixel filter on depth images (OpenCV)
// against an analytic image.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pivot/depth_filter.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot {
namespace {

constexpr double kDeg = M_PI / 180;

struct Perceived {
  sim::Scene scene;
  sim::SceneCapture capture;
  PerceptionResult result;
  logs::Status status;
  ObjectPrimitive truth;  // in the frame of the capture's cloud
};

Perceived perceive_scene(std::uint64_t seed, const sim::SensorStress& stress,
                         bool top_board = false, double voxel = 0.003) {
  Perceived p;
  EXPECT_TRUE(sim::sample_scene(seed, {}, p.scene).is_ok());
  p.scene.shelf.top_board = top_board;
  sim::CaptureOptions o;
  o.stress = stress;
  o.voxel_size = voxel;
  const logs::Status captured = sim::capture_scene(p.scene, o, p.capture);
  EXPECT_TRUE(captured.is_ok()) << captured.message();
  p.status = perceive(p.capture.fused.positions, {}, p.result);
  p.truth = sim::true_primitive(p.scene.objects[0]);
  p.truth.X_WO = p.capture.X_WtiltW * p.truth.X_WO;
  return p;
}

// Shape right, centre within `position` and sides within `dimension` of the truth (the issue's
// goals are 3 mm / 4 mm medians and 8 mm p90; per scene the bound is the p90's).
void expect_right(const Perceived& p, double position, double dimension) {
  ASSERT_TRUE(p.status.is_ok()) << p.status.message();
  const PrimitiveError e = compare_primitives(p.result.object, p.truth);
  EXPECT_TRUE(e.type_matches);
  EXPECT_LT(e.position_error, position);
  EXPECT_LT(e.max_dimension_error, dimension);
}

TEST(PerceptionStress, DepthNoiseOf2point5MillimetresAtHalfAMetre) {
  sim::SensorStress stress;
  stress.axial_sigma_at_half_metre = 0.0025;
  // Before the robust noise bands these scenes ended in "2 objects found" or a fit 15 cm off.
  for (std::uint64_t seed : {1000u, 1001u, 1002u, 1003u, 1005u}) {
    SCOPED_TRACE(seed);
    const Perceived p = perceive_scene(seed, stress);
    expect_right(p, 0.010, 0.015);
    // The floor's noise is measured, not assumed: about 3 mm at the shelf's distance.
    EXPECT_GT(p.result.diagnostics.floor_noise, 0.002);
    EXPECT_LT(p.result.diagnostics.floor_noise, 0.006);
  }
}

// The floor's patch ends where the board does: its open front edge is where the planner keeps
// objects from overhanging and where placements stop, its sides where the walls stand. The truth
// is the simulator's own floor patch (sim::shelf_planes: the board between the walls, from its
// front edge to the back wall), compared by the reach of each patch along the shelf's axes. Until
// 2026-12-25 the patch was the world-aligned box around the floor's inliers: a shelf yawed by a
// few degrees gave a patch 1–4 cm past the front edge at its corners, and the floor points that
// the depth noise carries past a wall's foot stretched it 1–2 cm under the side walls.
TEST(PerceptionStress, TheFloorPatchEndsAtTheBoardsEdges) {
  const auto floor_of = [](const std::vector<EnvironmentPlane>& planes) {
    const EnvironmentPlane* floor = nullptr;
    for (const EnvironmentPlane& q : planes)
      if (q.role == PlaneRole::kFloor && floor == nullptr) floor = &q;
    return floor;
  };
  for (std::uint64_t seed : {1000u, 1001u, 1002u, 1003u, 1005u, 23u}) {
    SCOPED_TRACE(seed);
    const Perceived p = perceive_scene(seed, {});
    ASSERT_TRUE(p.status.is_ok()) << p.status.message();
    const std::vector<EnvironmentPlane> truth_planes = sim::shelf_planes(p.scene.shelf);
    const EnvironmentPlane* seen = floor_of(p.result.planes);
    const EnvironmentPlane* truth = floor_of(truth_planes);
    ASSERT_NE(seen, nullptr);
    ASSERT_NE(truth, nullptr);
    const Eigen::Matrix3d R_WS = p.scene.shelf.X_WS().linear();
    const auto reach = [](const EnvironmentPlane& f, const Eigen::Vector3d& a) {
      return f.centre_W.dot(a) + std::abs(f.axis_u_W.dot(a)) * f.half_size(0) +
             std::abs(f.axis_v_W.dot(a)) * f.half_size(1);
    };
    const auto has = [&](PlaneRole role) {
      for (const EnvironmentPlane& q : truth_planes)
        if (q.role == role) return true;
      return false;
    };
    // The front edge; the sides where a wall stands (a corner shelf's open side: the board runs
    // on under where the wall would be, past the patch sim::shelf_planes gives).
    std::vector<Eigen::Vector3d> edges{Eigen::Vector3d(0, -1, 0)};
    if (has(PlaneRole::kLeftWall)) edges.emplace_back(-1, 0, 0);
    if (has(PlaneRole::kRightWall)) edges.emplace_back(1, 0, 0);
    for (const Eigen::Vector3d& a_S : edges) {
      SCOPED_TRACE(a_S.transpose());
      const Eigen::Vector3d a = R_WS * a_S;
      EXPECT_NEAR(reach(*seen, a), reach(*truth, a), 0.006);
    }
  }
}

TEST(PerceptionStress, FlyingPixelsAtAThirdOfTheEdgesAreDropped) {
  sim::SensorStress stress;
  stress.flying_pixels = 0.35;
  // Seed 1003 has a divider, whose front edge the flying pixels hid ("2 objects found").
  for (std::uint64_t seed : {1000u, 1003u, 1004u}) {
    SCOPED_TRACE(seed);
    const Perceived p = perceive_scene(seed, stress);
    expect_right(p, 0.005, 0.010);
    EXPECT_GT(p.result.diagnostics.sparse_points, 20);
    // Dropped points are in neither list.
    EXPECT_LT(p.result.object_indices.size() + p.result.environment_indices.size(),
              p.capture.fused.size());
  }
}

TEST(PerceptionStress, ATiltedWorldFrameIsLevelledFromTheFloor) {
  sim::SensorStress stress;
  stress.tilt = 2 * kDeg;
  const Perceived p = perceive_scene(1000, stress);
  expect_right(p, 0.005, 0.010);
  EXPECT_NEAR(p.result.diagnostics.floor_tilt, 2 * kDeg, 0.3 * kDeg);
  // The floor plane is reported in the cloud's (tilted) frame.
  const Eigen::Vector3d up = p.capture.X_WtiltW.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(p.result.planes[0].normal_W.dot(up), std::cos(0.3 * kDeg));
  EXPECT_EQ(compare_primitives(p.result.object, p.truth).type_matches, true);
  EXPECT_LT(compare_primitives(p.result.object, p.truth).rotation_error, 2 * kDeg);  // the goal
}

TEST(PerceptionStress, AFloorFarFromLevelIsAnError) {
  Perceived p = perceive_scene(1000, {});
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(static_cast<float>(10 * kDeg), Eigen::Vector3f::UnitX()).toRotationMatrix();
  std::vector<Eigen::Vector3f> tilted = p.capture.fused.positions;
  for (Eigen::Vector3f& q : tilted) q = R * q;
  PerceptionResult r;
  const logs::Status st = perceive(tilted, {}, r);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("degrees from level"), std::string::npos) << st.message();
}

TEST(PerceptionStress, ATopBoardsFrontEdgeIsNotAnObject) {
  // Seeds whose top board's front face formed clusters of 100–250 points ("3 objects found").
  for (std::uint64_t seed : {1005u, 1007u, 1009u}) {
    SCOPED_TRACE(seed);
    const Perceived p = perceive_scene(seed, {}, /*top_board=*/true);
    expect_right(p, 0.005, 0.010);
    EXPECT_GE(p.result.diagnostics.floating_clusters, 1);
  }
}

TEST(PerceptionStress, ARawCloudIsReducedAndItsIndicesStillNameTheInput) {
  const Perceived p = perceive_scene(1000, {}, false, /*voxel=*/0.0);
  ASSERT_GT(p.capture.fused.size(), 100000u);
  expect_right(p, 0.005, 0.010);
  EXPECT_GT(p.result.diagnostics.reduced_points, 0);
  EXPECT_LT(p.result.diagnostics.reduced_points, static_cast<int>(p.capture.fused.size()) / 2);
  // Segmentation against the simulator's labels, over the input's own points.
  std::size_t object_labelled = 0, hits = 0;
  for (int i : p.result.object_indices) hits += p.capture.fused.labels[i] == sim::Label::kObject;
  for (sim::Label l : p.capture.fused.labels) object_labelled += l == sim::Label::kObject;
  EXPECT_GT(static_cast<double>(hits) / p.result.object_indices.size(), 0.95);
  EXPECT_GT(static_cast<double>(hits) / object_labelled, 0.85);
}

TEST(PerceptionStress, AStrayPointBelowTheFloorDoesNotHideIt) {
  Perceived p = perceive_scene(1000, {});
  std::vector<Eigen::Vector3f> cloud = p.capture.fused.positions;
  const Eigen::Vector3f below = cloud[0] - Eigen::Vector3f(0, 0, 0.30f);
  cloud.push_back(below);
  PerceptionResult r;
  const logs::Status st = perceive(cloud, {}, r);
  ASSERT_TRUE(st.is_ok()) << st.message();
  EXPECT_LT(compare_primitives(r.object, p.truth).position_error, 0.003);
}

TEST(PerceptionStress, TheTopBoardIsReadBackFromTheSceneFile) {
  sim::Scene s;
  ASSERT_TRUE(sim::sample_scene(1000, {}, s).is_ok());
  s.shelf.top_board = true;
  sim::Scene back;
  ASSERT_TRUE(sim::scene_from_json(sim::scene_to_json(s), back).is_ok());
  EXPECT_TRUE(back.shelf.top_board);
  s.shelf.top_board = false;
  EXPECT_EQ(sim::scene_to_json(s).find("top_board"), std::string::npos);  // old files unchanged
}

// A 40 × 30 image: a plane at 1.0 m, a 10 × 10 square at 0.5 m, a ramp rising 5 mm per pixel,
// a hole. Both sides of the square's silhouette go; the ramp, the hole's rim and the rest stay.
TEST(DepthEdges, BothSidesOfASilhouetteGoAndASlantedSurfaceStays) {
  const int w = 40, h = 30;
  std::vector<float> z(w * h, 1.0f);
  for (int v = 10; v < 20; ++v)
    for (int u = 5; u < 15; ++u) z[v * w + u] = 0.5f;
  for (int v = 0; v < h; ++v)
    for (int u = 25; u < 40; ++u) z[v * w + u] = 0.6f + 0.005f * (u - 25);
  z[2 * w + 20] = 0.0f;  // no return
  std::vector<float> out = z;
  int dropped = 0;
  ASSERT_TRUE(remove_depth_edges(w, h, out, {}, &dropped).is_ok());
  int expected = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      // A pixel goes where its 3×3 neighbourhood straddles the square's border (0.5 m jump), or
      // the boundary between the 1 m plane and the ramp's start (0.4 m jump).
      bool straddles = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int a = u + du, b = v + dv;
          if (a < 0 || b < 0 || a >= w || b >= h || z[b * w + a] <= 0 || z[v * w + u] <= 0)
            continue;
          straddles |= std::abs(z[b * w + a] - z[v * w + u]) > 0.1f;
        }
      expected += straddles;
      if (straddles)
        EXPECT_EQ(out[v * w + u], 0.0f) << u << "," << v;
      else
        EXPECT_EQ(out[v * w + u], z[v * w + u]) << u << "," << v;
    }
  EXPECT_EQ(dropped, expected);
  EXPECT_GT(expected, 60);
}

TEST(DepthEdges, BadSizesAreErrors) {
  std::vector<float> z(12, 1.0f);
  EXPECT_FALSE(remove_depth_edges(4, 4, z).is_ok());
  EXPECT_FALSE(remove_depth_edges(0, 12, z).is_ok());
  DepthEdgeOptions bad;
  bad.min_jump = NAN;
  EXPECT_FALSE(remove_depth_edges(4, 3, z, bad).is_ok());
}

}  // namespace
}  // namespace pivot
