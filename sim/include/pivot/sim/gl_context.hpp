// An off-screen OpenGL context with an RGBA8 colour buffer and a 24-bit depth buffer, behind a
// small interface so that back-ends (OSMesa today; EGL surfaceless once Mesa >= 25.1 drops OSMesa)
// can be swapped without touching callers. The GL it gives is the legacy compatibility profile
// (2.1).
#pragma once

#include <cstdint>
#include <memory>

#include "pivot/logs/status.hpp"

namespace pivot::sim {

using logs::Status;

// One context and its framebuffer. A context is current on one thread at a time; make it current
// on the calling thread before any GL call. Neither copyable nor movable (callers hold it by
// unique_ptr).
class GlContext {
 public:
  GlContext() = default;
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;
  GlContext(GlContext&&) = delete;
  GlContext& operator=(GlContext&&) = delete;
  virtual ~GlContext() = default;

  // Framebuffer size in pixels.
  [[nodiscard]] virtual int width() const = 0;
  [[nodiscard]] virtual int height() const = 0;
  // The back-end's name, for logs ("osmesa").
  [[nodiscard]] virtual const char* backend() const = 0;

  // Makes the context current on the calling thread, drawing into its framebuffer.
  virtual Status make_current() = 0;
  // Replaces the framebuffer with one of width x height (contents undefined) and makes it current.
  // Errors: non-positive size, a size over the back-end's maximum.
  virtual Status resize(int width, int height) = 0;
  // Finishes drawing and copies the colour buffer into `rgba` (4 * width * height bytes, r g b a),
  // row 0 at the top of the image. The context must be current.
  virtual Status read_rgba(std::uint8_t* rgba) = 0;
};

// An OSMesa context of width x height. On failure returns null and sets `status` (a non-positive
// size, a size over OSMesa's maximum, OSMesa refusing the context); on success status is ok.
[[nodiscard]] std::unique_ptr<GlContext> make_osmesa_context(int width, int height, Status& status);

// The best context this build offers (OSMesa for now); same contract as make_osmesa_context.
[[nodiscard]] std::unique_ptr<GlContext> make_default_gl_context(int width, int height,
                                                                 Status& status);

}  // namespace pivot::sim
