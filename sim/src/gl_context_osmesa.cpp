// The OSMesa back-end of GlContext: Mesa's software rasteriser drawing into a buffer we own.
#include <GL/gl.h>
#include <GL/osmesa.h>

#include <cstring>
#include <string>
#include <vector>

#include "pivot/sim/gl_context.hpp"

namespace pivot::sim {
namespace {

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

Status check_size(int width, int height) {
  if (width <= 0 || height <= 0) {
    return Status::error("osmesa: cannot make a " + size_text(width, height) + " framebuffer");
  }
  return Status::ok();
}

class OsmesaGlContext final : public GlContext {
 public:
  explicit OsmesaGlContext(OSMesaContext context) : context_(context) {}
  ~OsmesaGlContext() override {
    if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }

  int width() const override { return width_; }
  int height() const override { return height_; }
  const char* backend() const override { return "osmesa"; }

  Status make_current() override {
    if (OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_) ==
        GL_FALSE) {
      return Status::error("osmesa: OSMesaMakeCurrent refused a " + size_text(width_, height_) +
                           " framebuffer");
    }
    return Status::ok();
  }

  Status resize(int width, int height) override {
    PIVOT_RETURN_IF_ERROR(check_size(width, height));
    if (width > max_width_ || height > max_height_) {
      return Status::error("osmesa: a " + size_text(width, height) + " framebuffer exceeds the " +
                           size_text(max_width_, max_height_) + " maximum");
    }
    buffer_.assign(static_cast<std::size_t>(width) * height * 4, 0);
    width_ = width;
    height_ = height;
    return make_current();
  }

  // Learns OSMesa's size limits, which it reports only while a context is current (on 1x1).
  Status query_limits() {
    width_ = height_ = 1;
    buffer_.assign(4, 0);
    PIVOT_RETURN_IF_ERROR(make_current());
    OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &max_width_);
    OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &max_height_);
    return Status::ok();
  }

  Status read_rgba(std::uint8_t* rgba) override {
    if (OSMesaGetCurrentContext() != context_) {
      return Status::error("osmesa: read_rgba on a context that is not current");
    }
    glFinish();
    // OSMesa keeps row 0 at the bottom (GL order); images want it at the top.
    const std::size_t row_bytes = static_cast<std::size_t>(width_) * 4;
    for (int r = 0; r < height_; ++r) {
      std::memcpy(rgba + r * row_bytes, buffer_.data() + (height_ - 1 - r) * row_bytes, row_bytes);
    }
    return Status::ok();
  }

 private:
  OSMesaContext context_;
  int width_ = 0;
  int height_ = 0;
  GLint max_width_ = 0;
  GLint max_height_ = 0;
  std::vector<std::uint8_t> buffer_;  // RGBA8, OSMesa's colour buffer
};

}  // namespace

std::unique_ptr<GlContext> make_osmesa_context(int width, int height, Status& status) {
  status = check_size(width, height);
  if (!status.is_ok()) return nullptr;
  // RGBA colour, 24-bit depth, no stencil or accumulation, compatibility profile.
  OSMesaContext raw = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (raw == nullptr) {
    status = Status::error("osmesa: OSMesaCreateContextExt failed (RGBA, 24-bit depth)");
    return nullptr;
  }
  auto context = std::make_unique<OsmesaGlContext>(raw);
  status = context->query_limits();
  if (status.is_ok()) status = context->resize(width, height);
  if (!status.is_ok()) return nullptr;
  return context;
}

std::unique_ptr<GlContext> make_default_gl_context(int width, int height, Status& status) {
  return make_osmesa_context(width, height, status);
}

}  // namespace pivot::sim
