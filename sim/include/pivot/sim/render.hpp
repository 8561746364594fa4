// The simulator's off-screen debug renderer: bodies, point clouds and markers seen by a pinhole
// Camera, rasterised with OpenGL (fixed-function, compatibility profile) on a GlContext, returned
// as an RGBA8 image with row 0 at the top. Pixels land exactly where camera_model.hpp's project()
// puts them, principal point included: a world point p_W appears at continuous pixel coordinates
// project(camera.intrinsics, X_WCam⁻¹ p_W), i.e. in pixel (floor(u), floor(v)).
//
// Frames: everything is given in the world frame W (metres) except the light, which is fixed to the
// camera's optical frame Cam (z forward, x right, y down). Colours are RGBA in [0, 1]; alpha < 1
// blends over what was drawn before (bodies first, then markers, each in the order given).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "pivot/sim/camera_model.hpp"
#include "pivot/sim/gl_context.hpp"
#include "pivot/sim/png.hpp"
#include "pivot/sim/shapes.hpp"

namespace pivot::sim {

using Rgba = std::array<float, 4>;  // r, g, b, a in [0, 1]

// Solid arrow dimensions, metres. The head is shortened to the arrow's length when longer.
struct ArrowStyle {
  double shaft_radius_m = 0.004;
  double head_radius_m = 0.010;
  double head_length_m = 0.025;
};

enum class BoxStyle : std::uint8_t { kWireframe, kSolid };

// Debug drawing in the world frame, kept until clear(). Points and lines are unlit and keep their
// exact colour; solid shapes (arrows, solid boxes, spheres) are lit. Invalid input does not throw:
// the first problem is kept in status() and render() fails with it, except that non-finite points
// of a point cloud (invalid depth pixels) are skipped and counted. Copyable and movable.
class MarkerList {
 public:
  MarkerList() = default;
  MarkerList(const MarkerList&) = default;
  MarkerList& operator=(const MarkerList&) = default;
  MarkerList(MarkerList&&) = default;
  MarkerList& operator=(MarkerList&&) = default;

  // Removes every marker, the error and the skipped count.
  void clear();

  // One square point of size_px pixels centred on p_W's projection.
  void add_point(const Eigen::Vector3d& p_W, const Rgba& rgba, float size_px = 8.0f);
  // A point cloud in one colour, or with one colour per point (rgba.size() == p_W.size()).
  void add_points(std::span<const Eigen::Vector3f> p_W, const Rgba& rgba, float size_px = 3.0f);
  void add_points(std::span<const Eigen::Vector3f> p_W, std::span<const Rgba> rgba,
                  float size_px = 3.0f);
  // A segment from a_W to b_W, and a polyline through p_W (fewer than two points draw nothing).
  void add_line(const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W, const Rgba& rgba,
                float width_px = 2.0f);
  void add_line_strip(std::span<const Eigen::Vector3d> p_W, const Rgba& rgba,
                      float width_px = 2.0f);
  // A solid arrow from start_W to start_W + vector_W (a zero vector draws nothing).
  void add_arrow(const Eigen::Vector3d& start_W, const Eigen::Vector3d& vector_W, const Rgba& rgba,
                 const ArrowStyle& style = {});
  // Frame F's x, y, z axes as lines of axis_length_m from its origin, red, green, blue by default.
  void add_pose(const Eigen::Isometry3d& X_WF, double axis_length_m, float width_px = 3.0f,
                const std::array<Rgba, 3>& axis_rgba = {Rgba{0.9f, 0.1f, 0.1f, 1.0f},
                                                        Rgba{0.1f, 0.8f, 0.1f, 1.0f},
                                                        Rgba{0.1f, 0.2f, 0.9f, 1.0f}});
  // A box of full side lengths size_m centred at X_WB's origin along its axes.
  void add_box(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size_m, const Rgba& rgba,
               BoxStyle style = BoxStyle::kWireframe, float width_px = 2.0f);
  // A solid sphere of radius_m.
  void add_sphere(const Eigen::Vector3d& p_W, double radius_m, const Rgba& rgba);

  // Ok, or the first invalid marker ("marker 3 (arrow): non-finite start or vector").
  [[nodiscard]] const Status& status() const { return status_; }
  // Points of add_points skipped because a coordinate was not finite.
  [[nodiscard]] std::size_t skipped_points() const { return skipped_points_; }

  // A run of vertices drawn as one GL primitive; read by the renderer.
  enum class Primitive : std::uint8_t { kPoints, kLines, kTriangles };
  struct Batch {
    Primitive primitive;
    float size_px;  // point size or line width; unused for triangles
    int first;      // index of the first vertex
    int count;      // vertices: 1 per point, 2 per segment, 3 per triangle
  };
  [[nodiscard]] const std::vector<Batch>& batches() const { return batches_; }
  [[nodiscard]] const std::vector<Eigen::Vector3f>& positions_W() const { return p_W_; }
  [[nodiscard]] const std::vector<Eigen::Vector3f>& normals_W() const { return n_W_; }
  [[nodiscard]] const std::vector<Rgba>& colours() const { return rgba_; }

 private:
  void begin(Primitive primitive, float size_px);
  void vertex(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Rgba& rgba);
  void triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Rgba& rgba);
  void fail(const char* kind, const std::string& what);

  std::vector<Batch> batches_;
  std::vector<Eigen::Vector3f> p_W_;
  std::vector<Eigen::Vector3f> n_W_;  // zero for points and lines
  std::vector<Rgba> rgba_;
  int markers_ = 0;  // markers added, for error messages
  std::size_t skipped_points_ = 0;
  Status status_;
};

struct RenderOptions {
  Rgba background = {0.18f, 0.19f, 0.21f, 1.0f};  // clear colour, written exactly (x 255, rounded)
  // Direction toward a directional light, in the camera frame (default: above-left, behind).
  Eigen::Vector3d light_toward_Cam = Eigen::Vector3d(-0.3, -0.6, -1.0).normalized();
  // Lit colour = rgba * (ambient + (1 - ambient) * max(0, n . l)), per face; alpha unchanged.
  float ambient = 0.35f;
  // Depth range along the camera z, metres; nothing nearer or farther is drawn.
  double near_m = 0.01;
  double far_m = 50.0;
};

// Draws scenes into images. Holds a GlContext whose framebuffer follows the camera's image size.
// Each call makes the context current on the calling thread, so use one Renderer per thread at a
// time. Movable, not copyable.
class Renderer {
 public:
  // A renderer on make_default_gl_context(width, height). On failure returns null and sets status
  // (non-positive size, the context refused); on success status is ok.
  [[nodiscard]] static std::unique_ptr<Renderer> create(int width, int height, Status& status,
                                                        const RenderOptions& options = {});
  // A renderer on a given context (another back-end, or a fake one in tests); context not null.
  explicit Renderer(std::unique_ptr<GlContext> context, const RenderOptions& options = {});
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Renderer(Renderer&&) = default;
  Renderer& operator=(Renderer&&) = default;
  ~Renderer() = default;

  [[nodiscard]] const RenderOptions& options() const { return options_; }
  void set_options(const RenderOptions& options) { options_ = options; }
  void set_background(const Rgba& rgba) { options_.background = rgba; }

  // Draws `bodies` (their mesh in X_WB, their rgba, flat-shaded) and `markers` as seen by `camera`
  // into `image`, resized to camera.intrinsics' width x height (its buffer is reused). Errors
  // (input errors leave image unchanged): a non-positive image size; fx, fy not positive or
  // intrinsics not finite; a non-finite X_WCam or X_WB; a triangle index outside its mesh; bad
  // near/far; markers.status(); the context's own errors.
  Status render(const Camera& camera, std::span<const Body> bodies, const MarkerList& markers,
                RgbaImage& image);

  // The depth of `bodies` seen by `camera` (markers are not surfaces) into depth_m: metres along
  // the camera's z at each pixel centre, width x height, row 0 at the top, 0 where no body is; same
  // errors as render(). Drawn without the polygon offset that render() uses to keep markers in
  // front of the surfaces they lie on, so it is as exact as the 24-bit depth buffer.
  Status render_depth_m(const Camera& camera, std::span<const Body> bodies,
                        std::vector<float>& depth_m);

 private:
  Status check_inputs(const Camera& camera, std::span<const Body> bodies,
                      const MarkerList& markers) const;
  Status begin_frame(const Camera& camera, std::span<const Body> bodies, const MarkerList& markers);
  void draw_bodies(const Eigen::Isometry3d& X_CamW, std::span<const Body> bodies);
  void draw_markers(const Eigen::Isometry3d& X_CamW, const MarkerList& markers);

  std::unique_ptr<GlContext> context_;
  RenderOptions options_;
  // Workspace reused between renders: one vertex and one face normal per triangle corner.
  std::vector<Eigen::Vector3f> mesh_p_;
  std::vector<Eigen::Vector3f> mesh_n_;
  std::vector<float> depth_window_;
};

// The OpenGL projection matrix (column-major when mapped) taking camera-frame points (optical:
// z forward, y down; not GL's eye frame) to clip space so that the viewport lands each point where
// project() does. Exposed for tests.
[[nodiscard]] Eigen::Matrix4d gl_projection_Cam(const CameraIntrinsics& intrinsics, double near_m,
                                                double far_m);

}  // namespace pivot::sim
