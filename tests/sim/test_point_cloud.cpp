// Point clouds against independent truth: deprojection then projection returns the pixel centres,
// deprojected planes lie on the plane, fusion keeps cameras, the crop box against a test written
// with box axes, voxel downsampling of known grids, NaN handling and error messages.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "pivot/sim/point_cloud.hpp"
#include "sim/sim_test_util.hpp"

namespace pivot::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3f;

using testing::box_body;
using testing::translation;

// A floor, a wall and a tilted object seen from the front-right, rendered without noise.
struct Rendered {
  Camera camera;
  DepthImage image;
};

Rendered render_shelf(bool noise) {
  DepthScene scene = testing::shelf_scene();
  Rendered r{Camera{"front-right", CameraIntrinsics::d415(160, 120),
                    look_at({0.2, -0.35, 0.3}, {0, 0.15, 0.05})},
             {}};
  std::mt19937 rng(3);
  EXPECT_TRUE(render_depth(scene, r.camera, noise ? DepthNoise() : DepthNoise::off(), rng, r.image)
                  .is_ok());
  return r;
}

TEST(PointCloud, DeprojectThenProjectGivesPixelCentres) {
  for (const bool noise : {false, true}) {
    const Rendered r = render_shelf(noise);
    PointCloud cloud;
    CloudStats stats;
    ASSERT_TRUE(deproject_to_world(r.image, r.camera, cloud, 2, &stats).is_ok());
    std::size_t i = 0, returns = 0;
    const Isometry3d X_CamW = r.camera.X_WCam.inverse();
    for (int v = 0; v < r.image.height; ++v) {
      for (int u = 0; u < r.image.width; ++u) {
        if (r.image.depth_at(u, v) == 0) continue;
        ++returns;
        ASSERT_LT(i, cloud.size());
        const Vector3d p_Cam = X_CamW * cloud.positions[i].cast<double>();
        const Eigen::Vector2d px = project(r.camera.intrinsics, p_Cam);
        EXPECT_NEAR(px.x(), u + 0.5, 1e-3);
        EXPECT_NEAR(px.y(), v + 0.5, 1e-3);
        EXPECT_NEAR(p_Cam.z(), r.image.depth_at(u, v), 1e-6);
        EXPECT_EQ(cloud.labels[i], r.image.label_at(u, v));
        EXPECT_EQ(cloud.cameras[i], 2);
        ++i;
      }
    }
    EXPECT_EQ(i, cloud.size());
    EXPECT_EQ(stats.points_in, returns);
    EXPECT_EQ(stats.points_out, returns);
    EXPECT_EQ(stats.non_finite, 0u);
    EXPECT_GT(returns, 10000u);
  }
}

// Without noise, the floor's points lie on the floor's top (z = 0) or front (y = 0), the wall's on
// its face (y = 0.3) or top (z = 0.3).
TEST(PointCloud, DeprojectedSurfacesLieOnTheirPlanes) {
  const Rendered r = render_shelf(false);
  PointCloud cloud;
  ASSERT_TRUE(deproject_to_world(r.image, r.camera, cloud).is_ok());
  EXPECT_TRUE(cloud.cameras.empty());
  int floor = 0, wall = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vector3f& p = cloud.positions[i];
    if (cloud.labels[i] == Label::kShelfBottom) {
      EXPECT_LT(std::min(std::abs(p.z()), std::abs(p.y())), 1e-5f) << p.transpose();
      floor += std::abs(p.z()) < 1e-5f;
    } else if (cloud.labels[i] == Label::kShelfWall) {
      EXPECT_LT(std::min(std::abs(p.y() - 0.3f), std::abs(p.z() - 0.3f)), 1e-5f) << p.transpose();
      wall += std::abs(p.y() - 0.3f) < 1e-5f;
    }
  }
  EXPECT_GT(floor, 1000);
  EXPECT_GT(wall, 1000);
}

TEST(PointCloud, DeprojectSkipsMissesAndCountsBadDepth) {
  Camera cam{"tiny", CameraIntrinsics::d415(4, 2), Isometry3d::Identity()};
  DepthImage img;
  img.width = 4;
  img.height = 2;
  img.depth = {0.5f,
               0.0f,
               std::numeric_limits<float>::quiet_NaN(),
               0.7f,
               std::numeric_limits<float>::infinity(),
               -0.2f,
               0.0f,
               1.0f};
  img.labels.assign(8, Label::kObject);
  img.depth_exact = img.depth;
  PointCloud cloud;
  CloudStats stats;
  ASSERT_TRUE(deproject_to_world(img, cam, cloud, -1, &stats).is_ok());
  EXPECT_EQ(stats.points_in, 6u);
  EXPECT_EQ(stats.non_finite, 3u);
  EXPECT_EQ(stats.points_out, 3u);
  ASSERT_EQ(cloud.size(), 3u);
  for (const Vector3f& p : cloud.positions) EXPECT_TRUE(p.allFinite());
  EXPECT_FLOAT_EQ(cloud.positions[1].z(), 0.7f);
}

PointCloud cloud_of(const std::vector<Vector3f>& points, Label label = Label::kObject) {
  PointCloud c;
  c.positions = points;
  c.labels.assign(points.size(), label);
  return c;
}

TEST(PointCloud, FuseConcatenatesAndNumbersCameras) {
  PointCloud a = cloud_of({{0, 0, 0}, {1, 0, 0}});
  PointCloud b = cloud_of({{0, 1, 0}, {std::numeric_limits<float>::quiet_NaN(), 0, 0}, {0, 0, 1}},
                          Label::kShelfWall);
  PointCloud c = cloud_of({{2, 2, 2}});
  c.cameras = {7};
  const std::vector<PointCloud> clouds = {a, b, c};
  PointCloud fused;
  CloudStats stats;
  ASSERT_TRUE(fuse(clouds, fused, &stats).is_ok());
  EXPECT_EQ(stats.points_in, 6u);
  EXPECT_EQ(stats.non_finite, 1u);
  ASSERT_EQ(fused.size(), 5u);
  EXPECT_EQ(fused.cameras, (std::vector<std::int32_t>{0, 0, 1, 1, 7}));
  EXPECT_EQ(fused.labels[2], Label::kShelfWall);
  EXPECT_EQ(fused.positions[3], Vector3f(0, 0, 1));
}

TEST(PointCloud, CropBoxKeepsExactlyThePointsInside) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> coord(-0.5f, 0.5f);
  PointCloud cloud;
  for (int i = 0; i < 20000; ++i) {
    cloud.positions.emplace_back(coord(rng), coord(rng), coord(rng));
    cloud.labels.push_back(static_cast<Label>(i % 5));
    cloud.cameras.push_back(i % 3);
  }
  cloud.positions.emplace_back(std::numeric_limits<float>::infinity(), 0.f, 0.f);
  cloud.labels.push_back(Label::kObject);
  cloud.cameras.push_back(0);
  Isometry3d X_WBox = translation(0.05, -0.1, 0.02);
  X_WBox.linear() = (Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  const Vector3d size(0.3, 0.2, 0.4);
  PointCloud out;
  CloudStats stats;
  ASSERT_TRUE(crop_box(cloud, X_WBox, size, out, &stats).is_ok());
  EXPECT_EQ(stats.non_finite, 1u);
  // Independent test: distances along the box's axes from its centre.
  std::size_t j = 0;
  for (std::size_t i = 0; i + 1 < cloud.size(); ++i) {
    const Vector3d d = cloud.positions[i].cast<double>() - X_WBox.translation();
    bool inside = true;
    for (int a = 0; a < 3; ++a) inside &= std::abs(d.dot(X_WBox.linear().col(a))) <= size[a] / 2;
    if (!inside) continue;
    ASSERT_LT(j, out.size());
    EXPECT_EQ(out.positions[j], cloud.positions[i]);
    EXPECT_EQ(out.labels[j], cloud.labels[i]);
    EXPECT_EQ(out.cameras[j], cloud.cameras[i]);
    ++j;
  }
  EXPECT_EQ(j, out.size());
  EXPECT_GT(j, 400u);
  // The boundary is inside.
  PointCloud edge = cloud_of({{1, 0, 0}, {1.0001f, 0, 0}, {0, -1, 1}});
  ASSERT_TRUE(crop_box(edge, Isometry3d::Identity(), {2, 2, 2}, out).is_ok());
  EXPECT_EQ(out.size(), 2u);
}

// A 10 × 10 × 10 grid of 1 cm pitch, offset from the voxel boundaries, spanning negative
// coordinates, downsampled with 2 cm voxels: 125 voxels of 8 points each.
TEST(PointCloud, VoxelDownsampleOfKnownGrid) {
  PointCloud cloud;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      for (int k = 0; k < 10; ++k) {
        cloud.positions.emplace_back(-0.06f + 0.0025f + 0.01f * i, 0.0025f + 0.01f * j,
                                     -0.1f + 0.0025f + 0.01f * k);
        cloud.labels.push_back(Label::kShelfBottom);
      }
    }
  }
  PointCloud out;
  CloudStats stats;
  ASSERT_TRUE(voxel_downsample(cloud, 0.02, out, &stats).is_ok());
  EXPECT_EQ(stats.points_out, 125u);
  ASSERT_EQ(out.size(), 125u);
  EXPECT_TRUE(out.cameras.empty());
  // Voxels come out in order of first appearance: x slowest, as the grid was written.
  int n = 0;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k, ++n) {
        const Vector3f want(-0.06f + 0.0075f + 0.02f * i, 0.0075f + 0.02f * j,
                            -0.1f + 0.0075f + 0.02f * k);
        EXPECT_LT((out.positions[n] - want).norm(), 1e-6f) << n;
        EXPECT_EQ(out.labels[n], Label::kShelfBottom);
      }
    }
  }
  PointCloud again;
  ASSERT_TRUE(voxel_downsample(cloud, 0.02, again).is_ok());
  EXPECT_EQ(again.positions, out.positions);
}

TEST(PointCloud, VoxelLabelAndCameraByMajority) {
  // Voxel A: 3 object points, 1 floor point; voxel B: a 1–1 tie; a NaN point between them.
  PointCloud cloud = cloud_of({{0.01f, 0.01f, 0.01f},
                               {0.02f, 0.01f, 0.01f},
                               {0.03f, 0.01f, 0.01f},
                               {std::numeric_limits<float>::quiet_NaN(), 0, 0},
                               {0.04f, 0.01f, 0.01f},
                               {0.11f, 0.01f, 0.01f},
                               {0.13f, 0.01f, 0.01f}});
  cloud.labels = {Label::kShelfBottom, Label::kObject,    Label::kObject, Label::kObject,
                  Label::kObject,      Label::kShelfWall, Label::kObject};
  cloud.cameras = {2, 2, 1, 0, 1, 3, 0};
  PointCloud out;
  CloudStats stats;
  ASSERT_TRUE(voxel_downsample(cloud, 0.1, out, &stats).is_ok());
  EXPECT_EQ(stats.non_finite, 1u);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out.positions[0].x(), 0.025f, 1e-7f);
  EXPECT_EQ(out.labels[0], Label::kObject);
  EXPECT_EQ(out.cameras[0], 1);  // 2, 2, 1, 1: a tie, to the smaller index
  EXPECT_NEAR(out.positions[1].x(), 0.12f, 1e-7f);
  EXPECT_EQ(out.labels[1], Label::kObject);  // kObject (1) beats kShelfWall (3) on a tie
  EXPECT_EQ(out.cameras[1], 0);
}

TEST(PointCloudErrors, BadInputGivesMessages) {
  PointCloud cloud = cloud_of({{0, 0, 0}, {1, 1, 1}});
  PointCloud out;
  EXPECT_EQ(voxel_downsample(cloud, 0.0, out).message(),
            "voxel_downsample: voxel size 0 must be finite and positive");
  EXPECT_EQ(voxel_downsample(cloud, -0.01, out).message(),
            "voxel_downsample: voxel size -0.01 must be finite and positive");
  EXPECT_EQ(voxel_downsample(cloud, NAN, out).message(),
            "voxel_downsample: voxel size nan must be finite and positive");
  EXPECT_EQ(voxel_downsample(cloud, 1e-7, out).message(),
            "voxel_downsample: point 1 is more than 2^20 voxels of 1e-07 m from the origin");
  EXPECT_EQ(voxel_downsample(cloud, 0.1, cloud).message(),
            "voxel_downsample: out must not be the input cloud");
  EXPECT_EQ(crop_box(cloud, Isometry3d::Identity(), {1, 0, 1}, out).message(),
            "crop_box: size (1, 0, 1) must be finite and positive");
  EXPECT_EQ(crop_box(cloud, translation(0, NAN, 0), {1, 1, 1}, out).message(),
            "crop_box: pose X_WBox is not finite");
  PointCloud broken = cloud;
  broken.labels.pop_back();
  EXPECT_EQ(crop_box(broken, Isometry3d::Identity(), {1, 1, 1}, out).message(),
            "crop_box: point cloud has 2 positions but 1 labels");
  broken = cloud;
  broken.cameras = {0, 1, 2};
  const std::vector<PointCloud> clouds = {cloud, broken};
  EXPECT_EQ(fuse(clouds, out).message(),
            "fuse: cloud 1: point cloud has 2 positions but 3 camera indices");

  const Rendered r = render_shelf(false);
  Camera bad = r.camera;
  bad.X_WCam.linear()(2, 2) = NAN;
  EXPECT_EQ(deproject_to_world(r.image, bad, out).message(),
            "deproject_to_world: camera 'front-right': pose X_WCam is not finite");
  Camera other = r.camera;
  other.intrinsics = CameraIntrinsics::d415(320, 240);
  EXPECT_EQ(
      deproject_to_world(r.image, other, out).message(),
      "deproject_to_world: depth image 160x120 does not match camera 'front-right' (320x240)");
  DepthImage short_image = r.image;
  short_image.labels.resize(10);
  EXPECT_EQ(deproject_to_world(short_image, r.camera, out).message(),
            "deproject_to_world: depth image buffers hold 19200 depths and 10 labels, not 19200");
  Camera empty = r.camera;
  empty.intrinsics.width = 0;
  EXPECT_EQ(deproject_to_world(r.image, empty, out).message(),
            "deproject_to_world: camera 'front-right': image size 0x120 must be positive and at "
            "most 16384 a side");
}

}  // namespace
}  // namespace pivot::sim
