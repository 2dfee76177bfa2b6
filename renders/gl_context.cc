#include "renders/gl_context.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>
#include <fmt/format.h>

#include <cstring>
#include <vector>

#include "renders/render_error.h"

#ifndef GL_PACK_INVERT_MESA
#define GL_PACK_INVERT_MESA 0x8758
#endif

namespace lb {
namespace {

bool HasExtension(const char* name) {
  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i) {
    const char* e = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
    if (e && std::strcmp(e, name) == 0) return true;
  }
  return false;
}

class OsMesaContext : public GlContext {
 public:
  OsMesaContext(int width, int height) : width_(width), height_(height) {
    if (width < 1 || height < 1) {
      throw GlUnavailableError(
          fmt::format("OSMesa: default buffer size {}x{} must be at least 1x1", width, height));
    }
    // Allocated before the context: a failed allocation then leaves no context behind.
    buffer_.resize(static_cast<size_t>(width) * height * 4);
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_STENCIL_BITS,
                           8,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           0};
    context_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!context_) {
      // Older Mesa without the attribute entry point: the plain OSMesaCreateContextExt call.
      context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    }
    if (!context_) {
      throw GlUnavailableError(
          "OSMesa: OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0) failed (is libOSMesa built "
          "with llvmpipe or softpipe? Mesa >= 25.1 has no OSMesa: use an EGL context)");
    }
    if (!MakeCurrent()) {
      OSMesaDestroyContext(context_);
      throw GlUnavailableError(
          fmt::format("OSMesa: OSMesaMakeCurrent({}x{}) failed", width, height));
    }
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    description_ =
        fmt::format("OSMesa: {}, OpenGL {}", renderer ? renderer : "?", version ? version : "?");
    GLint major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 33) {
      OSMesaDestroyContext(context_);
      throw GlUnavailableError(fmt::format("{}: the renderer needs OpenGL 3.3 or newer (got {}.{})",
                                           description_, major, minor));
    }
    GLint max_rb = 0, max_vp[2] = {0, 0};
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_vp);
    max_size_ = std::min<int>(max_rb, std::min(max_vp[0], max_vp[1]));
  }
  ~OsMesaContext() override {
    if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }
  bool MakeCurrent() override {
    return OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_) ==
           GL_TRUE;
  }
  void ReleaseCurrent() override {
    if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  }
  std::string Describe() const override { return description_; }
  int max_size() const override { return max_size_; }

 private:
  OSMesaContext context_ = nullptr;
  int width_, height_;
  std::vector<unsigned char> buffer_;
  std::string description_;
  int max_size_ = 0;
};

}  // namespace

std::unique_ptr<GlContext> MakeOsMesaContext(int width, int height) {
  return std::make_unique<OsMesaContext>(width, height);
}

std::unique_ptr<GlContext> MakeGlContext() { return MakeOsMesaContext(16, 16); }

int MaxSamples() {
  GLint n = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &n);
  return n;
}

RenderTarget::RenderTarget(int width, int height, int samples)
    : width_(width), height_(height), samples_(samples > 1 ? samples : 0) {
  GLint max_rb = 0, max_samples = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (width < 1 || height < 1 || width > max_rb || height > max_rb) {
    throw RenderError(
        fmt::format("render target {}x{}: each side must be 1..{} pixels", width, height, max_rb));
  }
  if (samples_ > max_samples) {
    throw RenderError(fmt::format("render target: {} samples requested, this GL allows at most {}",
                                  samples_, max_samples));
  }
  // The drawn framebuffer (multisampled or not).
  glGenFramebuffers(1, &draw_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  glGenRenderbuffers(1, &color_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  glGenRenderbuffers(1, &depth_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_DEPTH24_STENCIL8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                            depth_rb_);
  GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw RenderError(
        fmt::format("render target {}x{} ({} samples): framebuffer incomplete "
                    "(status 0x{:x})",
                    width, height, samples_, status));
  }
  // Multisampled colour is resolved into a plain framebuffer before reading.
  if (samples_ > 0) {
    glGenFramebuffers(1, &resolve_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
    glGenRenderbuffers(1, &resolve_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, resolve_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_rb_);
    status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      throw RenderError(
          fmt::format("render target {}x{}: resolve framebuffer incomplete "
                      "(status 0x{:x})",
                      width, height, status));
    }
  }
  pack_invert_ = HasExtension("GL_MESA_pack_invert");
  Bind();
}

RenderTarget::~RenderTarget() {
  const GLuint fbos[] = {draw_fbo_, resolve_fbo_};
  const GLuint rbs[] = {color_rb_, depth_rb_, resolve_rb_};
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glDeleteFramebuffers(2, fbos);
  glDeleteRenderbuffers(3, rbs);
}

void RenderTarget::Bind() {
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  glViewport(0, 0, width_, height_);
}

void RenderTarget::ReadRgba(Image* out) {
  out->Resize(width_, height_);
  GLuint read_fbo = draw_fbo_;
  if (samples_ > 0) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
    read_fbo = resolve_fbo_;
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, read_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (pack_invert_) {
    glPixelStorei(GL_PACK_INVERT_MESA, GL_TRUE);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out->rgba.data());
    glPixelStorei(GL_PACK_INVERT_MESA, GL_FALSE);
  } else {
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out->rgba.data());
    // Flip rows in place: GL rows are bottom-up.
    const size_t row = static_cast<size_t>(width_) * 4;
    std::vector<uint8_t> tmp(row);
    for (int y = 0; y < height_ / 2; ++y) {
      uint8_t* a = out->rgba.data() + y * row;
      uint8_t* b = out->rgba.data() + (height_ - 1 - y) * row;
      std::memcpy(tmp.data(), a, row);
      std::memcpy(a, b, row);
      std::memcpy(b, tmp.data(), row);
    }
  }
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
}

void CopyRect(RenderTarget& src, const PixelRect& r, RenderTarget& dst, int dst_x, int dst_y,
              bool depth_stencil) {
  if (r.empty()) return;
  const int sy = src.height() - r.y - r.height;
  const int dy = dst.height() - dst_y - r.height;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, src.framebuffer());
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, dst.framebuffer());
  GLbitfield mask = GL_COLOR_BUFFER_BIT;
  if (depth_stencil) mask |= GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT;
  glBlitFramebuffer(r.x, sy, r.x + r.width, sy + r.height, dst_x, dy, dst_x + r.width,
                    dy + r.height, mask, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, dst.framebuffer());
}

}  // namespace lb
