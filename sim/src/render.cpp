#include "pivot/sim/render.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <string>

namespace pivot::sim {
namespace {

constexpr int kRoundSegments = 16;  // facets around arrows and spheres

bool finite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

std::string fmt(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", x);
  return buffer;
}

// Two unit vectors completing `axis` (unit) to a right-handed orthonormal basis.
void basis_around(const Eigen::Vector3d& axis, Eigen::Vector3d& u, Eigen::Vector3d& w) {
  u = axis.unitOrthogonal();
  w = axis.cross(u);
}

// Converts GL's error flag to a Status.
Status gl_error_status() {
  const GLenum error = glGetError();
  if (error == GL_NO_ERROR) return Status::ok();
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%04x", error);
  return Status::error(std::string("OpenGL error ") + hex);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// MarkerList

void MarkerList::clear() { *this = MarkerList(); }

void MarkerList::fail(const char* kind, const std::string& what) {
  if (status_.is_ok()) {
    status_ = Status::error("marker " + std::to_string(markers_) + " (" + kind + "): " + what);
  }
}

void MarkerList::begin(Primitive primitive, float size_px) {
  // Extend the last batch when it draws the same way; otherwise open a new one.
  if (!batches_.empty() && batches_.back().primitive == primitive &&
      (primitive == Primitive::kTriangles || batches_.back().size_px == size_px)) {
    return;
  }
  batches_.push_back({primitive, size_px, static_cast<int>(p_W_.size()), 0});
}

void MarkerList::vertex(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Rgba& rgba) {
  p_W_.push_back(p_W.cast<float>());
  n_W_.push_back(n_W.cast<float>());
  rgba_.push_back(rgba);
  ++batches_.back().count;
}

void MarkerList::triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& c, const Rgba& rgba) {
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  vertex(a, n, rgba);
  vertex(b, n, rgba);
  vertex(c, n, rgba);
}

void MarkerList::add_point(const Eigen::Vector3d& p_W, const Rgba& rgba, float size_px) {
  ++markers_;
  if (!p_W.allFinite()) return fail("point", "non-finite position");
  if (!(size_px > 0)) return fail("point", "size " + fmt(size_px) + " px is not positive");
  begin(Primitive::kPoints, size_px);
  vertex(p_W, Eigen::Vector3d::Zero(), rgba);
}

void MarkerList::add_points(std::span<const Eigen::Vector3f> p_W, const Rgba& rgba, float size_px) {
  add_points(p_W, std::span<const Rgba>(&rgba, 1), size_px);
}

void MarkerList::add_points(std::span<const Eigen::Vector3f> p_W, std::span<const Rgba> rgba,
                            float size_px) {
  ++markers_;
  if (rgba.size() != 1 && rgba.size() != p_W.size()) {
    return fail("points", std::to_string(p_W.size()) + " points but " +
                              std::to_string(rgba.size()) + " colours");
  }
  if (!(size_px > 0)) return fail("points", "size " + fmt(size_px) + " px is not positive");
  if (p_W.empty()) return;
  begin(Primitive::kPoints, size_px);
  for (std::size_t i = 0; i < p_W.size(); ++i) {
    if (!p_W[i].allFinite()) {
      ++skipped_points_;
      continue;
    }
    vertex(p_W[i].cast<double>(), Eigen::Vector3d::Zero(), rgba[rgba.size() == 1 ? 0 : i]);
  }
}

void MarkerList::add_line(const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W, const Rgba& rgba,
                          float width_px) {
  const Eigen::Vector3d p[2] = {a_W, b_W};
  add_line_strip(p, rgba, width_px);
}

void MarkerList::add_line_strip(std::span<const Eigen::Vector3d> p_W, const Rgba& rgba,
                                float width_px) {
  ++markers_;
  for (const auto& p : p_W) {
    if (!p.allFinite()) return fail("line", "non-finite vertex");
  }
  if (!(width_px > 0)) return fail("line", "width " + fmt(width_px) + " px is not positive");
  if (p_W.size() < 2) return;
  begin(Primitive::kLines, width_px);
  for (std::size_t i = 0; i + 1 < p_W.size(); ++i) {
    vertex(p_W[i], Eigen::Vector3d::Zero(), rgba);
    vertex(p_W[i + 1], Eigen::Vector3d::Zero(), rgba);
  }
}

void MarkerList::add_arrow(const Eigen::Vector3d& start_W, const Eigen::Vector3d& vector_W,
                           const Rgba& rgba, const ArrowStyle& style) {
  ++markers_;
  if (!start_W.allFinite() || !vector_W.allFinite()) {
    return fail("arrow", "non-finite start or vector");
  }
  if (!(style.shaft_radius_m > 0 && style.head_radius_m > 0 && style.head_length_m > 0)) {
    return fail("arrow", "style radii and head length must be positive");
  }
  const double length = vector_W.norm();
  if (length == 0) return;
  const Eigen::Vector3d axis = vector_W / length;
  Eigen::Vector3d u, w;
  basis_around(axis, u, w);
  const double head = std::min(style.head_length_m, length);
  const Eigen::Vector3d base = start_W + (length - head) * axis, tip = start_W + vector_W;
  const double rs = style.shaft_radius_m, rh = style.head_radius_m;
  begin(Primitive::kTriangles, 0);
  for (int k = 0; k < kRoundSegments; ++k) {
    const double a0 = 2 * M_PI * k / kRoundSegments, a1 = 2 * M_PI * (k + 1) / kRoundSegments;
    const Eigen::Vector3d r0 = std::cos(a0) * u + std::sin(a0) * w;
    const Eigen::Vector3d r1 = std::cos(a1) * u + std::sin(a1) * w;
    // Shaft: end disc at the start, then the side (skipped when the head takes the whole length).
    if (length > head) {
      triangle(start_W, start_W + rs * r1, start_W + rs * r0, rgba);
      triangle(start_W + rs * r0, start_W + rs * r1, base + rs * r1, rgba);
      triangle(start_W + rs * r0, base + rs * r1, base + rs * r0, rgba);
    }
    // Head: base disc, then the cone.
    triangle(base, base + rh * r1, base + rh * r0, rgba);
    triangle(base + rh * r0, base + rh * r1, tip, rgba);
  }
}

void MarkerList::add_pose(const Eigen::Isometry3d& X_WF, double axis_length_m, float width_px,
                          const std::array<Rgba, 3>& axis_rgba) {
  ++markers_;
  if (!finite(X_WF)) return fail("pose", "non-finite X_WF");
  if (!(axis_length_m > 0)) return fail("pose", "axis length must be positive");
  if (!(width_px > 0)) return fail("pose", "width " + fmt(width_px) + " px is not positive");
  begin(Primitive::kLines, width_px);
  const Eigen::Vector3d origin = X_WF.translation();
  for (int i = 0; i < 3; ++i) {
    vertex(origin, Eigen::Vector3d::Zero(), axis_rgba[i]);
    vertex(origin + axis_length_m * X_WF.linear().col(i), Eigen::Vector3d::Zero(), axis_rgba[i]);
  }
}

void MarkerList::add_box(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size_m,
                         const Rgba& rgba, BoxStyle style, float width_px) {
  ++markers_;
  if (!finite(X_WB) || !size_m.allFinite()) return fail("box", "non-finite X_WB or size");
  if (!(width_px > 0)) return fail("box", "width " + fmt(width_px) + " px is not positive");
  const TriangleMesh mesh = make_box_mesh(size_m);
  if (style == BoxStyle::kSolid) {
    begin(Primitive::kTriangles, 0);
    for (const auto& t : mesh.triangles) {
      triangle(X_WB * mesh.vertices[t[0]].cast<double>(), X_WB * mesh.vertices[t[1]].cast<double>(),
               X_WB * mesh.vertices[t[2]].cast<double>(), rgba);
    }
    return;
  }
  // Wireframe: the 12 edges join corners whose indices differ in one bit (make_box_mesh's order).
  begin(Primitive::kLines, width_px);
  for (int i = 0; i < 8; ++i) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      if ((i & bit) != 0) continue;
      vertex(X_WB * mesh.vertices[i].cast<double>(), Eigen::Vector3d::Zero(), rgba);
      vertex(X_WB * mesh.vertices[i | bit].cast<double>(), Eigen::Vector3d::Zero(), rgba);
    }
  }
}

void MarkerList::add_sphere(const Eigen::Vector3d& p_W, double radius_m, const Rgba& rgba) {
  ++markers_;
  if (!p_W.allFinite()) return fail("sphere", "non-finite centre");
  if (!(radius_m > 0 && std::isfinite(radius_m))) return fail("sphere", "radius must be positive");
  const int rings = kRoundSegments / 2;
  auto at = [&](int ring, int k) {
    const double theta = M_PI * ring / rings, phi = 2 * M_PI * k / kRoundSegments;
    return Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                           std::cos(theta));
  };
  // Smooth shading: each corner carries its radial normal.
  begin(Primitive::kTriangles, 0);
  for (int ring = 0; ring < rings; ++ring) {
    for (int k = 0; k < kRoundSegments; ++k) {
      const Eigen::Vector3d a = at(ring, k), b = at(ring + 1, k), c = at(ring + 1, k + 1),
                            d = at(ring, k + 1);
      for (const auto& n : {a, b, c, a, c, d}) vertex(p_W + radius_m * n, n, rgba);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Renderer

Eigen::Matrix4d gl_projection_Cam(const CameraIntrinsics& k, double near_m, double far_m) {
  // x_ndc = (2 u / W) - 1 and y_ndc = 1 - (2 v / H) with (u, v) = project(k, p); w_clip = z.
  const double W = k.width, H = k.height;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2 * k.fx / W;
  P(0, 2) = 2 * k.cx / W - 1;
  P(1, 1) = -2 * k.fy / H;
  P(1, 2) = 1 - 2 * k.cy / H;
  P(2, 2) = (far_m + near_m) / (far_m - near_m);
  P(2, 3) = -2 * far_m * near_m / (far_m - near_m);
  P(3, 2) = 1;
  return P;
}

std::unique_ptr<Renderer> Renderer::create(int width, int height, Status& status,
                                           const RenderOptions& options) {
  std::unique_ptr<GlContext> context = make_default_gl_context(width, height, status);
  if (!context) return nullptr;
  return std::make_unique<Renderer>(std::move(context), options);
}

Renderer::Renderer(std::unique_ptr<GlContext> context, const RenderOptions& options)
    : context_(std::move(context)), options_(options) {
  assert(context_ != nullptr);
}

Status Renderer::check_inputs(const Camera& camera, std::span<const Body> bodies,
                              const MarkerList& markers) const {
  const CameraIntrinsics& k = camera.intrinsics;
  const std::string name = "camera '" + camera.name + "'";
  if (k.width <= 0 || k.height <= 0) {
    return Status::error(name + " has a " + std::to_string(k.width) + "x" +
                         std::to_string(k.height) + " image");
  }
  if (!(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
        std::isfinite(k.cy))) {
    return Status::error(name + " has invalid intrinsics (fx " + fmt(k.fx) + ", fy " + fmt(k.fy) +
                         ", cx " + fmt(k.cx) + ", cy " + fmt(k.cy) + ")");
  }
  if (!finite(camera.X_WCam)) return Status::error(name + " has a non-finite pose X_WCam");
  if (!(options_.near_m > 0 && options_.far_m > options_.near_m && std::isfinite(options_.far_m))) {
    return Status::error("near " + fmt(options_.near_m) + " m and far " + fmt(options_.far_m) +
                         " m must satisfy 0 < near < far");
  }
  for (const Body& body : bodies) {
    if (!finite(body.X_WB)) return Status::error("body '" + body.name + "' has a non-finite X_WB");
    const int n = static_cast<int>(body.mesh.vertices.size());
    for (std::size_t t = 0; t < body.mesh.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = body.mesh.triangles[t];
      if (tri.minCoeff() < 0 || tri.maxCoeff() >= n) {
        return Status::error("body '" + body.name + "' triangle " + std::to_string(t) +
                             " indexes outside its " + std::to_string(n) + " vertices");
      }
    }
  }
  return markers.status().with_context("markers");
}

Status Renderer::begin_frame(const Camera& camera, std::span<const Body> bodies,
                             const MarkerList& markers) {
  PIVOT_RETURN_IF_ERROR(check_inputs(camera, bodies, markers));
  // The framebuffer follows the camera's size.
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  if (context_->width() != width || context_->height() != height) {
    PIVOT_RETURN_IF_ERROR(context_->resize(width, height));
  } else {
    PIVOT_RETURN_IF_ERROR(context_->make_current());
  }
  const Rgba& bg = options_.background;
  glViewport(0, 0, camera.intrinsics.width, camera.intrinsics.height);
  glClearColor(bg[0], bg[1], bg[2], bg[3]);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glDisable(GL_DITHER);
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  // The offset render() puts surfaces at, behind the lines and points drawn on them.
  glPolygonOffset(1.0f, 1.0f);
  // Projection straight from the optical frame: the modelview is X_CamW (X_CamB for bodies).
  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4d P = gl_projection_Cam(camera.intrinsics, options_.near_m, options_.far_m);
  glLoadMatrixd(P.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  // One directional light fixed to the camera, lighting both faces; colour tracks glColor.
  const float a = options_.ambient, d = 1.0f - options_.ambient;
  const float ambient[4] = {a, a, a, 1}, diffuse[4] = {d, d, d, 1}, none[4] = {0, 0, 0, 1};
  const Eigen::Vector3f l = options_.light_toward_Cam.normalized().cast<float>();
  const float position[4] = {l.x(), l.y(), l.z(), 0};
  glLightfv(GL_LIGHT0, GL_POSITION, position);
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
  glLightfv(GL_LIGHT0, GL_SPECULAR, none);
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, none);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  glEnable(GL_LIGHT0);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  glEnable(GL_COLOR_MATERIAL);
  glShadeModel(GL_SMOOTH);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  return Status::ok();
}

void Renderer::draw_bodies(const Eigen::Isometry3d& X_CamW, std::span<const Body> bodies) {
  glEnable(GL_LIGHTING);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  for (const Body& body : bodies) {
    // Flat shading: every corner of a triangle carries the face normal.
    const TriangleMesh& mesh = body.mesh;
    mesh_p_.resize(3 * mesh.triangles.size());
    mesh_n_.resize(3 * mesh.triangles.size());
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const Eigen::Vector3f& a = mesh.vertices[mesh.triangles[t][0]];
      const Eigen::Vector3f& b = mesh.vertices[mesh.triangles[t][1]];
      const Eigen::Vector3f& c = mesh.vertices[mesh.triangles[t][2]];
      const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
      mesh_p_[3 * t] = a;
      mesh_p_[3 * t + 1] = b;
      mesh_p_[3 * t + 2] = c;
      mesh_n_[3 * t] = mesh_n_[3 * t + 1] = mesh_n_[3 * t + 2] = n;
    }
    const Eigen::Isometry3d X_CamB = X_CamW * body.X_WB;
    glLoadMatrixd(X_CamB.matrix().data());
    glColor4fv(body.rgba.data());
    glVertexPointer(3, GL_FLOAT, sizeof(Eigen::Vector3f), mesh_p_.data());
    glNormalPointer(GL_FLOAT, sizeof(Eigen::Vector3f), mesh_n_.data());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh_p_.size()));
  }
  glDisableClientState(GL_NORMAL_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

void Renderer::draw_markers(const Eigen::Isometry3d& X_CamW, const MarkerList& markers) {
  if (markers.batches().empty()) return;
  glLoadMatrixd(X_CamW.matrix().data());
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, sizeof(Eigen::Vector3f), markers.positions_W().data());
  glNormalPointer(GL_FLOAT, sizeof(Eigen::Vector3f), markers.normals_W().data());
  glColorPointer(4, GL_FLOAT, sizeof(Rgba), markers.colours().data());
  for (const MarkerList::Batch& batch : markers.batches()) {
    // Solid shapes are lit; points and lines keep their exact colour.
    switch (batch.primitive) {
      case MarkerList::Primitive::kTriangles:
        glEnable(GL_LIGHTING);
        glDrawArrays(GL_TRIANGLES, batch.first, batch.count);
        break;
      case MarkerList::Primitive::kLines:
        glDisable(GL_LIGHTING);
        glLineWidth(batch.size_px);
        glDrawArrays(GL_LINES, batch.first, batch.count);
        break;
      case MarkerList::Primitive::kPoints:
        glDisable(GL_LIGHTING);
        glPointSize(batch.size_px);
        glDrawArrays(GL_POINTS, batch.first, batch.count);
        break;
    }
  }
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_NORMAL_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

Status Renderer::render(const Camera& camera, std::span<const Body> bodies,
                        const MarkerList& markers, RgbaImage& image) {
  PIVOT_RETURN_IF_ERROR(begin_frame(camera, bodies, markers).with_context("render"));
  const Eigen::Isometry3d X_CamW = camera.X_WCam.inverse();
  // Surfaces sit slightly behind lines and points drawn on them.
  glEnable(GL_POLYGON_OFFSET_FILL);
  draw_bodies(X_CamW, bodies);
  draw_markers(X_CamW, markers);
  glDisable(GL_POLYGON_OFFSET_FILL);
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  image.width = width;
  image.height = height;
  image.pixels.resize(static_cast<std::size_t>(width) * height * 4);
  PIVOT_RETURN_IF_ERROR(context_->read_rgba(image.pixels.data()).with_context("render"));
  return gl_error_status().with_context("render");
}

Status Renderer::render_depth_m(const Camera& camera, std::span<const Body> bodies,
                                std::vector<float>& depth_m) {
  PIVOT_RETURN_IF_ERROR(begin_frame(camera, bodies, MarkerList()).with_context("render_depth_m"));
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  draw_bodies(camera.X_WCam.inverse(), bodies);
  const int width = camera.intrinsics.width, height = camera.intrinsics.height;
  depth_window_.resize(static_cast<std::size_t>(width) * height);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width, height, GL_DEPTH_COMPONENT, GL_FLOAT, depth_window_.data());
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  PIVOT_RETURN_IF_ERROR(gl_error_status().with_context("render_depth_m"));
  // Window depth d in [0, 1] back to z: z_ndc = 2 d - 1 = P22 + P23 / z; GL rows run bottom-up.
  const Eigen::Matrix4d P = gl_projection_Cam(camera.intrinsics, options_.near_m, options_.far_m);
  depth_m.resize(depth_window_.size());
  for (int r = 0; r < height; ++r) {
    const float* src = depth_window_.data() + static_cast<std::size_t>(height - 1 - r) * width;
    float* dst = depth_m.data() + static_cast<std::size_t>(r) * width;
    for (int c = 0; c < width; ++c) {
      const double d = src[c];
      dst[c] = d >= 1.0 ? 0.0f : static_cast<float>(P(2, 3) / (2 * d - 1 - P(2, 2)));
    }
  }
  return Status::ok();
}

}  // namespace pivot::sim
