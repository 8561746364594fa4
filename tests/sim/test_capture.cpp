// A captured scene against its ground truth: with noise off, every object point lies on the
// object's surface and every floor point on the floor; the capture is deterministic; the log a
// capture writes is valid, holds the expected topics, and gives the scene back.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/scene_log.hpp"

namespace pivot::sim {
namespace {

// Distance from p to the surface of a box of `size` at X_WB.
double box_surface_distance(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size,
                            const Eigen::Vector3f& p_W) {
  const Eigen::Vector3d q = (X_WB.inverse() * p_W.cast<double>()).cwiseAbs() - size / 2;
  if ((q.array() <= 0).all()) return -q.maxCoeff();  // inside: distance to the nearest face
  return q.cwiseMax(0.0).norm();
}

Scene test_scene(std::uint64_t seed, bool noise) {
  SamplerOptions opt;
  opt.objects = {"sugar_box", "cracker_box", "potted_meat_can"};
  Scene s;
  EXPECT_TRUE(sample_scene(seed, opt, s).is_ok());
  s.depth_noise = noise;
  return s;
}

TEST(Capture, NoiselessPointsLieOnTheTruth) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Scene s = test_scene(seed, false);
    SceneCapture cap;
    CaptureOptions o;
    o.voxel_size = 0;  // every return
    const Status st = capture_scene(s, o, cap);
    ASSERT_TRUE(st.is_ok()) << st.message();
    ASSERT_EQ(cap.depth.size(), 3u);
    std::size_t object = 0, floor = 0;
    const Eigen::Isometry3d X_SW = s.shelf.X_WS().inverse();
    for (std::size_t i = 0; i < cap.fused.size(); ++i) {
      const Eigen::Vector3f& p = cap.fused.positions[i];
      if (cap.fused.labels[i] == Label::kObject) {
        ++object;
        EXPECT_LT(box_surface_distance(s.objects[0].X_WO, s.objects[0].dimensions, p), 1e-4)
            << "seed " << seed;
      } else if (cap.fused.labels[i] == Label::kShelfBottom) {
        const double z = (X_SW * p.cast<double>()).z();
        if (z > -1e-4) {  // the top face (the front edge is seen too)
          ++floor;
          EXPECT_NEAR(z, 0.0, 1e-4);
        }
      }
    }
    EXPECT_GT(object, 200u) << "the rig should see the object, seed " << seed;
    EXPECT_GT(floor, 1000u);
    EXPECT_EQ(cap.deprojection.non_finite, 0u);
  }
}

TEST(Capture, SameSeedSameImagesAndSameLog) {
  const Scene s = test_scene(4, true);
  SceneCapture a, b;
  ASSERT_TRUE(capture_scene(s, {}, a).is_ok());
  ASSERT_TRUE(capture_scene(s, {}, b).is_ok());
  for (std::size_t i = 0; i < a.depth.size(); ++i) EXPECT_EQ(a.depth[i].depth, b.depth[i].depth);
  EXPECT_EQ(a.fused.positions, b.fused.positions);
  // Noise is on: the noisy image differs from the ideal one.
  Scene ideal = s;
  ideal.depth_noise = false;
  SceneCapture c;
  ASSERT_TRUE(capture_scene(ideal, {}, c).is_ok());
  EXPECT_NE(a.depth[0].depth, c.depth[0].depth);

  auto write = [&](const std::string& path) {
    std::vector<RgbaImage> debug;
    EXPECT_TRUE(render_debug_images(s, a, debug).is_ok());
    logs::Recorder rec;
    EXPECT_TRUE(rec.open(path).is_ok());
    EXPECT_TRUE(log_scene(rec, s, a, debug, 0).is_ok());
    EXPECT_TRUE(rec.close().is_ok());
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string p1 = std::string(PIVOT_TEST_LOG_DIR) + "/scene_capture.mcap";
  const std::string p2 = std::string(PIVOT_TEST_SCRATCH_DIR) + "/scene_capture_again.mcap";
  EXPECT_EQ(write(p1), write(p2));
}

TEST(Capture, LogHoldsTheSceneForAViewer) {
  const std::string path = std::string(PIVOT_TEST_LOG_DIR) + "/scene_capture.mcap";
  const Scene s = test_scene(4, true);
  if (!std::ifstream(path)) GTEST_SKIP() << "written by SameSeedSameImagesAndSameLog";
  const Status valid = logs::validate_mcap(path);
  ASSERT_TRUE(valid.is_ok()) << valid.message();
  logs::FileSummary sum;
  ASSERT_TRUE(logs::summarize_mcap(path, sum).is_ok());
  std::map<std::string, std::string> types;
  for (const auto& c : sum.channels) types[c.channel.topic] = c.schema_name;
  EXPECT_EQ(types["/camera/front/depth"], "foxglove.RawImage");
  EXPECT_EQ(types["/camera/front_left/calibration"], "foxglove.CameraCalibration");
  EXPECT_EQ(types["/camera/front_right/debug"], "foxglove.CompressedImage");
  EXPECT_EQ(types["/perception/cloud"], "foxglove.PointCloud");
  EXPECT_EQ(types["/tf"], "foxglove.FrameTransforms");
  EXPECT_EQ(types["/truth/object"], "foxglove.PoseInFrame");
  EXPECT_EQ(types["/truth/scene"], "foxglove.SceneUpdate");
  EXPECT_EQ(sum.attachment_count, 1u);
  Scene back;
  ASSERT_TRUE(scene_from_log(path, back).is_ok());
  Scene expected;  // the same trip through the file format
  ASSERT_TRUE(scene_from_json(scene_to_json(s), expected).is_ok());
  EXPECT_EQ(scene_to_json(back), scene_to_json(expected));
}

TEST(Capture, RobotBodiesComeFromTheUrdf) {
  SceneRobot r;
  r.urdf = "panda.urdf";
  r.q = {0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4};
  std::vector<Body> links;
  ASSERT_TRUE(robot_bodies(r, links).is_ok());
  EXPECT_GE(links.size(), 8u);
  for (const Body& b : links) EXPECT_EQ(b.label, Label::kRobot);
  r.q.pop_back();
  EXPECT_NE(robot_bodies(r, links).message().find("robot.q has 6 values, the robot has 7 joints"),
            std::string::npos);
}

}  // namespace
}  // namespace pivot::sim
