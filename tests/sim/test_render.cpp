// Tests of the OSMesa debug renderer and PNG files: pixels are checked against camera_model's
// project() and a ray-box intersection, images against a libpng round trip.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>

#include "pivot/sim/render.hpp"

namespace pivot::sim {
namespace {

constexpr int kWidth = 160, kHeight = 120;
const Rgba kBackground = {20 / 255.0f, 40 / 255.0f, 60 / 255.0f, 1.0f};

using Pixel = std::array<int, 4>;

Pixel pixel_at(const RgbaImage& image, int u, int v) {
  const std::uint8_t* p = &image.pixels[4 * (static_cast<std::size_t>(v) * image.width + u)];
  return {p[0], p[1], p[2], p[3]};
}

// Within `tolerance` per channel (GL's float-to-byte conversion of a colour that is not k / 255).
::testing::AssertionResult near_bytes(const Pixel& p, const Pixel& want, int tolerance = 1) {
  for (int c = 0; c < 4; ++c) {
    if (std::abs(p[c] - want[c]) > tolerance) {
      return ::testing::AssertionFailure() << "channel " << c << ": " << p[c] << " vs " << want[c];
    }
  }
  return ::testing::AssertionSuccess();
}

Pixel bytes_of(const Rgba& rgba) {
  return {
      static_cast<int>(std::lround(rgba[0] * 255)), static_cast<int>(std::lround(rgba[1] * 255)),
      static_cast<int>(std::lround(rgba[2] * 255)), static_cast<int>(std::lround(rgba[3] * 255))};
}

// A scratch file path unique to this process.
std::string temp_path(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) /
          ("pivot_test_render_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

Camera make_camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  Camera camera;
  camera.name = "test";
  camera.intrinsics = CameraIntrinsics::d415(kWidth, kHeight);
  camera.X_WCam = look_at(eye, target);
  return camera;
}

Body make_box(const Eigen::Vector3d& centre_W, const Eigen::Vector3d& size, const Rgba& rgba) {
  Body body;
  body.name = "box";
  body.mesh = make_box_mesh(size);
  body.X_WB.translation() = centre_W;
  body.rgba = rgba;
  return body;
}

// Continuous pixel coordinates of a world point.
Eigen::Vector2d project_W(const Camera& camera, const Eigen::Vector3d& p_W) {
  return project(camera.intrinsics, camera.X_WCam.inverse() * p_W);
}

// Depth (camera z) where the ray through pixel (u, v)'s centre first hits an axis-aligned box.
double ray_box_depth(const Camera& camera, int u, int v, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  const Eigen::Vector3d d_Cam = deproject(camera.intrinsics, u, v, 1.0);
  const Eigen::Vector3d o = camera.X_WCam.translation(), d = camera.X_WCam.linear() * d_Cam;
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double a = (lo[i] - o[i]) / d[i], b = (hi[i] - o[i]) / d[i];
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  return t0 <= t1 ? t0 : -1;  // t along d_Cam, whose z is 1, is the depth
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Status status;
    RenderOptions options;
    options.background = kBackground;
    renderer_ = Renderer::create(kWidth, kHeight, status, options);
    ASSERT_TRUE(status.is_ok()) << status.message();
    ASSERT_NE(renderer_, nullptr);
  }

  RgbaImage render(const Camera& camera, std::span<const Body> bodies,
                   const MarkerList& markers = {}) {
    RgbaImage image;
    const Status status = renderer_->render(camera, bodies, markers, image);
    EXPECT_TRUE(status.is_ok()) << status.message();
    return image;
  }

  std::unique_ptr<Renderer> renderer_;
};

TEST_F(RenderTest, BoxCentrePixelHasBoxColourAndEmptyPixelHasBackground) {
  const Camera camera = make_camera({0.6, -0.8, 0.5}, {0, 0, 0.1});
  const Eigen::Vector3d centre(0, 0, 0.1), size(0.12, 0.1, 0.08);
  const Body box = make_box(centre, size, {0.9f, 0.15f, 0.1f, 1.0f});
  const RgbaImage image = render(camera, std::span(&box, 1));
  ASSERT_EQ(image.width, kWidth);
  ASSERT_EQ(image.height, kHeight);
  ASSERT_EQ(image.pixels.size(), 4u * kWidth * kHeight);

  // The box's colour, dimmed by lighting: red dominates.
  const Eigen::Vector2d uv = project_W(camera, centre);
  const int u = static_cast<int>(std::floor(uv.x())), v = static_cast<int>(std::floor(uv.y()));
  const Pixel p = pixel_at(image, u, v);
  EXPECT_GT(p[0], 80);
  EXPECT_GT(p[0], 3 * p[1]);
  EXPECT_GT(p[0], 3 * p[2]);
  EXPECT_EQ(p[3], 255);
  // Nothing in the top-left corner: the background exactly.
  EXPECT_EQ(pixel_at(image, 0, 0), bytes_of(kBackground));
  EXPECT_EQ(pixel_at(image, kWidth - 1, kHeight - 1), bytes_of(kBackground));

  // The depth buffer agrees with an independent ray-box intersection.
  std::vector<float> depth_m;
  ASSERT_TRUE(renderer_->render_depth_m(camera, std::span(&box, 1), depth_m).is_ok());
  ASSERT_EQ(depth_m.size(), static_cast<std::size_t>(kWidth * kHeight));
  const double truth = ray_box_depth(camera, u, v, centre - size / 2, centre + size / 2);
  ASSERT_GT(truth, 0);
  EXPECT_NEAR(depth_m[v * kWidth + u], truth, 1e-4);
  EXPECT_EQ(depth_m[0], 0.0f);
}

TEST_F(RenderTest, FaceTowardAHeadlightHasItsFullColour) {
  // Looking along +y at the box's -y face with the light behind the camera: n . l = 1.
  RenderOptions options = renderer_->options();
  options.light_toward_Cam = {0, 0, -1};
  renderer_->set_options(options);
  const Camera camera = make_camera({0, -1, 0}, {0, 0, 0});
  const Rgba colour = {40 / 255.0f, 200 / 255.0f, 120 / 255.0f, 1.0f};
  const Body box = make_box({0, 0, 0}, {0.2, 0.2, 0.2}, colour);
  const RgbaImage image = render(camera, std::span(&box, 1));
  EXPECT_TRUE(near_bytes(pixel_at(image, kWidth / 2, kHeight / 2), bytes_of(colour)));
}

TEST_F(RenderTest, PointMarkersLandInTheProjectedPixelForAnyPrincipalPoint) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u_px(1.0, kWidth - 1.0), v_px(1.0, kHeight - 1.0),
      z_m(0.6, 1.5);
  const Rgba green = {0.0f, 1.0f, 0.0f, 1.0f};
  for (const auto& [cx, cy] : {std::pair{80.0, 60.0}, {101.3, 47.6}, {55.5, 75.25}}) {
    Camera camera;
    camera.intrinsics = CameraIntrinsics::d415(kWidth, kHeight);
    camera.intrinsics.cx = cx;
    camera.intrinsics.cy = cy;
    camera.X_WCam = look_at({0.3, -1, 0.4}, {0, 0, 0.1});
    for (int trial = 0; trial < 8; ++trial) {
      // One 1-pixel point lights exactly the pixel that contains its projection.
      const double x = u_px(rng), y = v_px(rng), z = z_m(rng);  // drawn in a fixed order
      const Eigen::Vector3d p_Cam = pixel_ray(camera.intrinsics, x, y) * z;
      MarkerList markers;
      markers.add_point(camera.X_WCam * p_Cam, green, 1.0f);
      const RgbaImage image = render(camera, {}, markers);
      const Eigen::Vector2d uv = project(camera.intrinsics, p_Cam);
      const int u = static_cast<int>(std::floor(uv.x())), v = static_cast<int>(std::floor(uv.y()));
      ASSERT_TRUE(u >= 0 && u < kWidth && v >= 0 && v < kHeight);
      int lit = 0;
      for (int j = 0; j < kHeight; ++j) {
        for (int i = 0; i < kWidth; ++i) lit += pixel_at(image, i, j) != bytes_of(kBackground);
      }
      EXPECT_EQ(lit, 1) << "cx " << cx << " cy " << cy;
      EXPECT_EQ(pixel_at(image, u, v), bytes_of(green)) << "at " << uv.transpose();
    }
  }
}

TEST_F(RenderTest, PrincipalPointShiftsASphereAsProjectSays) {
  const Eigen::Vector3d centre(0.05, 0.02, 0.15);
  MarkerList markers;
  markers.add_sphere(centre, 0.02, {1.0f, 0.8f, 0.0f, 1.0f});
  Camera camera = make_camera({0.2, -0.9, 0.4}, {0, 0, 0.1});
  Eigen::Vector2d centroid[2], projected[2];
  for (int k = 0; k < 2; ++k) {
    if (k == 1) {
      camera.intrinsics.cx += 23;
      camera.intrinsics.cy -= 11;
    }
    const RgbaImage image = render(camera, {}, markers);
    // Centroid of the sphere's pixels (pixel centres at + 0.5).
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (int v = 0; v < kHeight; ++v) {
      for (int u = 0; u < kWidth; ++u) {
        if (pixel_at(image, u, v) == bytes_of(kBackground)) continue;
        sum += Eigen::Vector2d(u + 0.5, v + 0.5);
        ++count;
      }
    }
    ASSERT_GT(count, 10);
    centroid[k] = sum / count;
    projected[k] = project_W(camera, centre);
    EXPECT_LT((centroid[k] - projected[k]).norm(), 0.5) << centroid[k].transpose();
    const Pixel p =
        pixel_at(image, static_cast<int>(projected[k].x()), static_cast<int>(projected[k].y()));
    EXPECT_GT(p[0], 2 * p[2]);
    EXPECT_GT(p[1], 2 * p[2]);
  }
  EXPECT_NEAR(centroid[1].x() - centroid[0].x(), 23, 0.1);
  EXPECT_NEAR(centroid[1].y() - centroid[0].y(), -11, 0.1);
}

TEST_F(RenderTest, ArrowAppearsAlongItsProjectionAndNotBeyondItsTip) {
  const Camera camera = make_camera({0, -1, 0.3}, {0, 0, 0.1});
  const Eigen::Vector3d start(-0.15, 0, 0.1), vector(0.3, 0, 0);
  MarkerList markers;
  markers.add_arrow(start, vector, {0.1f, 0.3f, 1.0f, 1.0f}, {0.01, 0.02, 0.05});
  const RgbaImage image = render(camera, {}, markers);
  for (const double t : {0.2, 0.5, 0.8, 0.95}) {
    const Eigen::Vector2d uv = project_W(camera, start + t * vector);
    const Pixel p = pixel_at(image, static_cast<int>(uv.x()), static_cast<int>(uv.y()));
    EXPECT_GT(p[2], 2 * p[0]) << "t " << t;
    EXPECT_GT(p[2], p[1]) << "t " << t;
  }
  const Eigen::Vector2d beyond = project_W(camera, start + 1.15 * vector);
  EXPECT_EQ(pixel_at(image, static_cast<int>(beyond.x()), static_cast<int>(beyond.y())),
            bytes_of(kBackground));
}

TEST_F(RenderTest, LinesPosesBoxesAndCloudsDrawTheirColours) {
  const Camera camera = make_camera({0, -1, 0.3}, {0, 0, 0.1});
  MarkerList markers;
  const Rgba magenta = {1.0f, 0.0f, 1.0f, 1.0f}, cyan = {0.0f, 1.0f, 1.0f, 1.0f};
  markers.add_line({-0.2, 0, 0.25}, {0.2, 0, 0.25}, magenta, 3.0f);
  const std::vector<Eigen::Vector3d> strip = {{-0.2, 0, 0}, {0, 0, -0.05}, {0.2, 0, 0}};
  markers.add_line_strip(strip, cyan, 3.0f);
  markers.add_pose(Eigen::Isometry3d::Identity(), 0.1, 3.0f);
  markers.add_box(Eigen::Isometry3d(Eigen::Translation3d(0.15, 0, 0.15)), {0.05, 0.05, 0.05},
                  magenta, BoxStyle::kWireframe);
  std::vector<Eigen::Vector3f> cloud = {{-0.1f, 0, 0.15f}, {NAN, 0, 0}, {-0.12f, 0, 0.15f}};
  const std::vector<Rgba> cloud_rgba = {cyan, cyan, magenta};
  markers.add_points(cloud, cloud_rgba, 3.0f);
  ASSERT_TRUE(markers.status().is_ok()) << markers.status().message();
  EXPECT_EQ(markers.skipped_points(), 1u);
  const RgbaImage image = render(camera, {}, markers);
  auto at = [&](const Eigen::Vector3d& p_W) {
    const Eigen::Vector2d uv = project_W(camera, p_W);
    return pixel_at(image, static_cast<int>(uv.x()), static_cast<int>(uv.y()));
  };
  EXPECT_EQ(at({0.05, 0, 0.25}), bytes_of(magenta));
  EXPECT_EQ(at({-0.1, 0, -0.025}), bytes_of(cyan));
  EXPECT_TRUE(near_bytes(at({0.07, 0, 0}), bytes_of({0.9f, 0.1f, 0.1f, 1.0f})));  // x axis
  EXPECT_TRUE(near_bytes(at({0, 0, 0.07}), bytes_of({0.1f, 0.2f, 0.9f, 1.0f})));  // z axis
  EXPECT_EQ(at({0.175, -0.025, 0.15}), bytes_of(magenta));                        // a box edge
  EXPECT_EQ(at({-0.1, 0, 0.15}), bytes_of(cyan));
  EXPECT_EQ(at({-0.12, 0, 0.15}), bytes_of(magenta));
}

TEST_F(RenderTest, FramebufferFollowsTheCameraSize) {
  Camera camera = make_camera({0, -1, 0.3}, {0, 0, 0.1});
  camera.intrinsics = CameraIntrinsics::d415(64, 48);
  const RgbaImage small = render(camera, {});
  EXPECT_EQ(small.width, 64);
  EXPECT_EQ(small.height, 48);
  EXPECT_EQ(pixel_at(small, 63, 47), bytes_of(kBackground));
  camera.intrinsics = CameraIntrinsics::d415(kWidth, kHeight);
  EXPECT_EQ(render(camera, {}).pixels.size(), 4u * kWidth * kHeight);
}

TEST_F(RenderTest, RenderedImageSurvivesAPngRoundTrip) {
  const Camera camera = make_camera({0.6, -0.8, 0.5}, {0, 0, 0.1});
  const Body box = make_box({0, 0, 0.1}, {0.1, 0.1, 0.1}, {0.2f, 0.5f, 0.9f, 1.0f});
  MarkerList markers;
  markers.add_arrow({0, 0, 0.15}, {0, 0, 0.1}, {1.0f, 0.5f, 0.0f, 0.5f});
  const RgbaImage image = render(camera, std::span(&box, 1), markers);
  const std::string path = temp_path("roundtrip.png");
  ASSERT_TRUE(write_png(path, image).is_ok());
  RgbaImage back;
  const Status status = read_png(path, back);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(back.width, image.width);
  EXPECT_EQ(back.height, image.height);
  EXPECT_EQ(back.pixels, image.pixels);
  std::filesystem::remove(path);
}

TEST(Png, RgbAndGray16RoundTripExactly) {
  RgbImage rgb{3, 2, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18}};
  const std::string rgb_path = temp_path("rgb.png");
  ASSERT_TRUE(write_png(rgb_path, rgb).is_ok());
  RgbaImage rgba;
  ASSERT_TRUE(read_png(rgb_path, rgba).is_ok());
  ASSERT_EQ(rgba.pixels.size(), 24u);
  EXPECT_EQ(pixel_at(rgba, 2, 1), (Pixel{16, 17, 18, 255}));

  // 16-bit values in both bytes: the file is big-endian, so the 8-bit read sees the high byte.
  Gray16Image depth{4, 1, {0, 0x1234, 0xfedc, 65535}};
  const std::string depth_path = temp_path("depth.png");
  ASSERT_TRUE(write_png(depth_path, depth).is_ok());
  Gray16Image back;
  ASSERT_TRUE(read_png(depth_path, back).is_ok());
  EXPECT_EQ(back.width, 4);
  EXPECT_EQ(back.pixels, depth.pixels);
  ASSERT_TRUE(read_png(depth_path, rgba).is_ok());
  EXPECT_EQ(pixel_at(rgba, 1, 0), (Pixel{0x12, 0x12, 0x12, 255}));
  // A colour PNG is not a depth image.
  const Status wrong = read_png(rgb_path, back);
  EXPECT_EQ(wrong.message(), rgb_path + ": not a 16-bit grey PNG (colour type 2, 8 bits)");
  std::filesystem::remove(rgb_path);
  std::filesystem::remove(depth_path);
}

TEST(Png, ErrorsNameTheFile) {
  const RgbaImage image{2, 2, std::vector<std::uint8_t>(16, 7)};
  EXPECT_EQ(write_png("/nonexistent_dir/a.png", image).message(),
            "/nonexistent_dir/a.png: cannot open for writing: No such file or directory");
  EXPECT_EQ(write_png("x.png", RgbaImage{0, 2, {}}).message(), "x.png: cannot write a 0x2 image");
  EXPECT_EQ(write_png("x.png", RgbaImage{2, 2, std::vector<std::uint8_t>(15)}).message(),
            "x.png: pixel buffer holds 15 bytes but a 2x2 image needs 16");
  RgbaImage back;
  EXPECT_EQ(read_png("/nonexistent_dir/a.png", back).message(),
            "/nonexistent_dir/a.png: cannot open for reading: No such file or directory");
  const std::string path = temp_path("not_a.png");
  std::FILE* file = std::fopen(path.c_str(), "wb");
  ASSERT_NE(file, nullptr);
  std::fputs("this is not a PNG file at all", file);
  std::fclose(file);
  EXPECT_EQ(read_png(path, back).message(), path + ": Not a PNG file");
  // A PNG cut short fails with libpng's message rather than crashing.
  ASSERT_TRUE(write_png(path, image).is_ok());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 20);
  const Status truncated = read_png(path, back);
  EXPECT_FALSE(truncated.is_ok());
  EXPECT_EQ(truncated.message().rfind(path + ": ", 0), 0u) << truncated.message();
  std::filesystem::remove(path);
}

TEST_F(RenderTest, BadInputsFailWithMessages) {
  Camera camera = make_camera({0, -1, 0.3}, {0, 0, 0.1});
  RgbaImage image;
  auto message = [&](const Camera& c, std::span<const Body> bodies, const MarkerList& m) {
    return renderer_->render(c, bodies, m, image).message();
  };
  Camera zero = camera;
  zero.intrinsics.width = 0;
  EXPECT_EQ(message(zero, {}, {}), "render: camera 'test' has a 0x120 image");
  Camera no_focal = camera;
  no_focal.intrinsics.fx = 0;
  EXPECT_EQ(
      message(no_focal, {}, {}).rfind("render: camera 'test' has invalid intrinsics (fx 0,", 0),
      0u);
  Camera nan_pose = camera;
  nan_pose.X_WCam.translation().x() = NAN;
  EXPECT_EQ(message(nan_pose, {}, {}), "render: camera 'test' has a non-finite pose X_WCam");
  Body box = make_box({0, 0, 0}, {0.1, 0.1, 0.1}, {1, 0, 0, 1});
  box.X_WB.linear()(0, 1) = NAN;
  EXPECT_EQ(message(camera, std::span(&box, 1), {}), "render: body 'box' has a non-finite X_WB");
  box.X_WB = Eigen::Isometry3d::Identity();
  box.mesh.triangles[3].y() = 8;
  EXPECT_EQ(message(camera, std::span(&box, 1), {}),
            "render: body 'box' triangle 3 indexes outside its 8 vertices");
  MarkerList markers;
  markers.add_point({0, 0, 0}, {1, 1, 1, 1});
  markers.add_arrow({0, 0, 0}, {NAN, 0, 0}, {1, 1, 1, 1});
  markers.add_pose(Eigen::Isometry3d::Identity(), -1);  // a second error: the first is kept
  EXPECT_EQ(message(camera, {}, markers),
            "render: markers: marker 2 (arrow): non-finite start or vector");
  MarkerList cloud;
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1, 0, 0}};
  const std::vector<Rgba> rgba(3, Rgba{1, 1, 1, 1});
  cloud.add_points(p, rgba);
  EXPECT_EQ(cloud.status().message(), "marker 1 (points): 2 points but 3 colours");
  RenderOptions options = renderer_->options();
  options.near_m = 0;
  renderer_->set_options(options);
  EXPECT_EQ(message(camera, {}, {}), "render: near 0 m and far 50 m must satisfy 0 < near < far");
  EXPECT_TRUE(image.pixels.empty());  // untouched by every failure
}

TEST(RenderErrors, ContextCreationFailuresAreReported) {
  Status status;
  EXPECT_EQ(Renderer::create(0, 120, status), nullptr);
  EXPECT_EQ(status.message(), "osmesa: cannot make a 0x120 framebuffer");
  EXPECT_EQ(make_osmesa_context(160, -1, status), nullptr);
  EXPECT_EQ(status.message(), "osmesa: cannot make a 160x-1 framebuffer");
  EXPECT_EQ(make_osmesa_context(1 << 20, 1, status), nullptr);
  EXPECT_EQ(status.message(), "osmesa: a 1048576x1 framebuffer exceeds the 16384x16384 maximum");
  const std::unique_ptr<GlContext> context = make_default_gl_context(8, 8, status);
  ASSERT_NE(context, nullptr);
  EXPECT_STREQ(context->backend(), "osmesa");
  EXPECT_EQ(context->resize(1, 1 << 20).message(),
            "osmesa: a 1x1048576 framebuffer exceeds the 16384x16384 maximum");
}

// A back-end that cannot be made current, standing in for a lost EGL display.
class LostContext final : public GlContext {
 public:
  int width() const override { return 4; }
  int height() const override { return 4; }
  const char* backend() const override { return "lost"; }
  Status make_current() override { return Status::error("lost: display gone"); }
  Status resize(int, int) override { return Status::error("lost: display gone"); }
  Status read_rgba(std::uint8_t*) override { return Status::error("lost: display gone"); }
};

TEST(RenderErrors, BackEndErrorsPassThroughTheInterface) {
  Renderer renderer(std::make_unique<LostContext>());
  Camera camera;
  camera.name = "tiny";
  camera.intrinsics = CameraIntrinsics::d415(4, 4);
  RgbaImage image;
  EXPECT_EQ(renderer.render(camera, {}, {}, image).message(), "render: lost: display gone");
  camera.intrinsics = CameraIntrinsics::d415(8, 8);
  EXPECT_EQ(renderer.render(camera, {}, {}, image).message(), "render: lost: display gone");
}

TEST(RenderProjection, MatrixMapsCameraPointsToProjectedPixels) {
  CameraIntrinsics k = CameraIntrinsics::d415(kWidth, kHeight);
  k.cx = 70.25;
  k.cy = 66.5;
  const Eigen::Matrix4d P = gl_projection_Cam(k, 0.1, 10);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, -0.2, 0.5), Eigen::Vector3d(-1, 0.3, 4)}) {
    const Eigen::Vector4d clip = P * p.homogeneous();
    const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
    const Eigen::Vector2d uv = project(k, p);
    EXPECT_NEAR((ndc.x() + 1) / 2 * kWidth, uv.x(), 1e-9);
    EXPECT_NEAR((1 - ndc.y()) / 2 * kHeight, uv.y(), 1e-9);  // window y runs up, v down
  }
  // Near and far planes map to -1 and +1.
  const Eigen::Vector4d near = P * Eigen::Vector4d(0, 0, 0.1, 1),
                        far = P * Eigen::Vector4d(0, 0, 10, 1);
  EXPECT_NEAR(near.z() / near.w(), -1, 1e-12);
  EXPECT_NEAR(far.z() / far.w(), 1, 1e-12);
}

}  // namespace
}  // namespace pivot::sim
