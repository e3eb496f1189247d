#include "vtkSortLastCompositeDrawer.h"

#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtk_glew.h"

#include "slSparseImage.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace
{
// SHADER: draws the composite where something was rasterized (depth < 1) and
// leaves the framebuffer elsewhere; depth goes to the depth buffer so later
// depth-tested drawing agrees with the composite. The quad covers only the
// active rectangle; texelFetch maps window pixels to image pixels exactly
// (slOrigin: the image's lower-left corner in the window).
const char* DrawFS = R"GLSL(//VTK::System::Dec
in vec2 texCoord;
uniform sampler2D slColor;
uniform sampler2D slDepth;
uniform ivec2 slOrigin;
//VTK::Output::Dec
void main()
{
  ivec2 p = ivec2(gl_FragCoord.xy) - slOrigin;
  float z = texelFetch(slDepth, p, 0).r;
  // texCoord (always >= 0) is read so the quad's attribute stays bound.
  if (z >= 1.0 || texCoord.x < -1.0)
  {
    discard;
  }
  gl_FragData[0] = texelFetch(slColor, p, 0);
  gl_FragDepth = z;
}
)GLSL";

// (Re)allocates a texture only when the size changes.
void EnsureTexture(vtkTextureObject* t, vtkOpenGLRenderWindow* win, int w, int h, int comps, int type)
{
  t->SetContext(win);
  if (!t->GetHandle() || static_cast<int>(t->GetWidth()) != w ||
    static_cast<int>(t->GetHeight()) != h)
  {
    t->Allocate2D(w, h, comps, type);
  }
}

// Uploads the rectangle r of a rowLength-wide client image into the same
// place of the texture.
void UploadRect(vtkTextureObject* t, const sortlast::PixelRect& r, int rowLength,
  unsigned int format, unsigned int type, const void* pixels)
{
  t->Bind();
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, rowLength);
  glPixelStorei(GL_UNPACK_SKIP_PIXELS, r.X0);
  glPixelStorei(GL_UNPACK_SKIP_ROWS, r.Y0);
  glTexSubImage2D(
    GL_TEXTURE_2D, 0, r.X0, r.Y0, r.X1 - r.X0, r.Y1 - r.Y0, format, type, pixels);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glPixelStorei(GL_UNPACK_SKIP_PIXELS, 0);
  glPixelStorei(GL_UNPACK_SKIP_ROWS, 0);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
}

// The depth buffers UPLOAD can write.
enum class DepthKind
{
  Unsupported,
  D24S8,
  D24,
  D32,
  D32F
};

// UPLOAD's merge of one row: the covered pixels' colour (depth bits below
// 1.0f's, slZMerge.h's DepthIsActive) over the background: with Solid the
// one colour `background` (nothing is read from `out`), else the read-back
// one already in `out`; `depth` gets their depth clamped to >= 0 and 1 (the
// cleared depth) elsewhere, as the target stores it. Fixed-point depth
// as OpenGL converts it, round(z (2^b - 1)): 24 bits as GL_UNSIGNED_INT_24_8
// with stencil 0 (the cleared stencil) or, without stencil, as a normalized
// 32-bit value that converts back to them exactly. Integer selects only: a
// float compare would stop GCC vectorizing the loop.
template <DepthKind Kind, bool Solid, typename Depth>
inline __attribute__((always_inline)) void MergeRow(const float* z, const unsigned char* color,
  unsigned char* out, Depth* depth, int w, std::uint32_t background)
{
  for (int x = 0; x < w; ++x)
  {
    std::int32_t bits;
    std::memcpy(&bits, z + x, 4);
    const std::uint32_t keep = bits < 0x3f800000 ? 0u : ~0u; // uncovered: keep the background
    std::uint32_t c, o = background;
    std::memcpy(&c, color + 4 * x, 4);
    if constexpr (!Solid)
    {
      std::memcpy(&o, out + 4 * x, 4);
    }
    o = (o & keep) | (c & ~keep);
    std::memcpy(out + 4 * x, &o, 4);
    const std::int32_t clamped = bits < 0 ? 0 : bits; // negative depth: 0
    const std::int32_t ziBits = static_cast<std::int32_t>(
      (static_cast<std::uint32_t>(clamped) & ~keep) | (0x3f800000u & keep));
    float zi;
    std::memcpy(&zi, &ziBits, 4);
    if constexpr (Kind == DepthKind::D32F)
    {
      depth[x] = zi;
    }
    else if constexpr (Kind == DepthKind::D32)
    {
      depth[x] = static_cast<std::uint32_t>(static_cast<double>(zi) * 4294967295.0 + 0.5);
    }
    else
    {
      const auto d24 = static_cast<std::uint32_t>(
        static_cast<std::int32_t>(static_cast<double>(zi) * 16777215.0 + 0.5));
      depth[x] = (d24 << 8) | (Kind == DepthKind::D24 ? d24 >> 16 : 0u);
    }
  }
}

// The row merges for the render framebuffers met every frame: VTK's with a
// stencil (24-bit depth + 8 stencil bits) and without (32-bit normalized
// depth, the SortLast view's default), with AVX2 and AVX-512 clones where the
// CPU has them (only AVX-512 converts doubles to unsigned 32-bit in vectors).
// `background` null: over the colour already in `out`.
template <DepthKind Kind, typename Depth>
inline __attribute__((always_inline)) void MergeRowAny(const float* z,
  const unsigned char* color, unsigned char* out, Depth* depth, int w,
  const std::uint32_t* background)
{
  if (background)
  {
    MergeRow<Kind, true>(z, color, out, depth, w, *background);
  }
  else
  {
    MergeRow<Kind, false>(z, color, out, depth, w, 0u);
  }
}

__attribute__((target_clones("avx512f", "avx2", "default"))) void MergeRowD24S8(const float* z,
  const unsigned char* color, unsigned char* out, std::uint32_t* depth, int w,
  const std::uint32_t* background)
{
  MergeRowAny<DepthKind::D24S8>(z, color, out, depth, w, background);
}

__attribute__((target_clones("avx512f", "avx2", "default"))) void MergeRowD32(const float* z,
  const unsigned char* color, unsigned char* out, std::uint32_t* depth, int w,
  const std::uint32_t* background)
{
  MergeRowAny<DepthKind::D32>(z, color, out, depth, w, background);
}

const char* DepthKindName(DepthKind kind)
{
  switch (kind)
  {
    case DepthKind::D24S8:
      return "d24s8";
    case DepthKind::D24:
      return "d24";
    case DepthKind::D32:
      return "d32";
    case DepthKind::D32F:
      return "d32f";
    default:
      return "";
  }
}

GLint AttachmentParameter(GLenum attachment, GLenum name)
{
  GLint v = 0;
  glGetFramebufferAttachmentParameteriv(GL_DRAW_FRAMEBUFFER, attachment, name, &v);
  return v;
}

// The depth format of the framebuffer bound for drawing (colour buffer
// `drawBuffer`) if UPLOAD can write its attachments, else Unsupported: both
// must be single-sample textures (level 0, no cube face or layer), colour
// RGBA8 (linear), depth 24 (+ 8 stencil) or 32-bit float.
DepthKind UploadTarget(GLint drawFbo, GLenum drawBuffer)
{
  if (drawFbo == 0 || drawBuffer < GL_COLOR_ATTACHMENT0 || drawBuffer > GL_COLOR_ATTACHMENT15)
  {
    return DepthKind::Unsupported;
  }
  GLint samples = 0;
  glGetIntegerv(GL_SAMPLES, &samples);
  if (samples != 0)
  {
    return DepthKind::Unsupported;
  }
  for (GLenum a : { drawBuffer, static_cast<GLenum>(GL_DEPTH_ATTACHMENT) })
  {
    if (AttachmentParameter(a, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE) != GL_TEXTURE ||
      AttachmentParameter(a, GL_FRAMEBUFFER_ATTACHMENT_TEXTURE_LEVEL) != 0 ||
      AttachmentParameter(a, GL_FRAMEBUFFER_ATTACHMENT_TEXTURE_CUBE_MAP_FACE) != 0 ||
      AttachmentParameter(a, GL_FRAMEBUFFER_ATTACHMENT_LAYERED) != GL_FALSE)
    {
      return DepthKind::Unsupported;
    }
  }
  const GLenum sizes[4] = { GL_FRAMEBUFFER_ATTACHMENT_RED_SIZE,
    GL_FRAMEBUFFER_ATTACHMENT_GREEN_SIZE, GL_FRAMEBUFFER_ATTACHMENT_BLUE_SIZE,
    GL_FRAMEBUFFER_ATTACHMENT_ALPHA_SIZE };
  for (GLenum s : sizes)
  {
    if (AttachmentParameter(drawBuffer, s) != 8)
    {
      return DepthKind::Unsupported;
    }
  }
  if (AttachmentParameter(drawBuffer, GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE) !=
      GL_UNSIGNED_NORMALIZED ||
    AttachmentParameter(drawBuffer, GL_FRAMEBUFFER_ATTACHMENT_COLOR_ENCODING) != GL_LINEAR)
  {
    return DepthKind::Unsupported;
  }
  const GLint bits = AttachmentParameter(GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE);
  const GLint stencil =
    AttachmentParameter(GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE);
  const GLint type =
    AttachmentParameter(GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_COMPONENT_TYPE);
  if (bits == 24 && stencil == 8 && type == GL_UNSIGNED_NORMALIZED)
  {
    return DepthKind::D24S8;
  }
  if (bits == 24 && stencil == 0 && type == GL_UNSIGNED_NORMALIZED)
  {
    return DepthKind::D24;
  }
  if (bits == 32 && stencil == 0 && type == GL_UNSIGNED_NORMALIZED)
  {
    return DepthKind::D32;
  }
  if (bits == 32 && stencil == 0 && type == GL_FLOAT)
  {
    return DepthKind::D32F;
  }
  return DepthKind::Unsupported;
}
}

struct vtkSortLastCompositeDrawer::vtkInternals
{
  // SHADER
  vtkTextureObject* ColorTexture = nullptr;
  vtkTextureObject* DepthTexture = nullptr;
  vtkOpenGLQuadHelper* Quad = nullptr;
  // UPLOAD: the rectangle, read back and merged
  std::vector<unsigned char> Color;
  std::vector<float> Depth;
  std::vector<std::uint32_t> Packed; // depth, 24-bit buffers
  bool UploadRefused = false;

  template <typename T>
  static void Free(T*& o, vtkWindow* w)
  {
    if (o)
    {
      o->ReleaseGraphicsResources(w);
      o->Delete();
      o = nullptr;
    }
  }

  void Release(vtkWindow* w)
  {
    Free(this->ColorTexture, w);
    Free(this->DepthTexture, w);
    delete this->Quad;
    this->Quad = nullptr;
  }

  bool Upload(vtkOpenGLRenderWindow* win, int x0, int y0, const sortlast::ImageRGBAZ& image,
    const sortlast::PixelRect& r, DepthKind kind, GLint drawFbo, GLenum drawBuffer,
    bool solidBackground);
  bool Shade(vtkOpenGLRenderWindow* win, int x0, int y0, const sortlast::ImageRGBAZ& image,
    const sortlast::PixelRect& r);
};

bool vtkSortLastCompositeDrawer::vtkInternals::Upload(vtkOpenGLRenderWindow* win, int x0,
  int y0, const sortlast::ImageRGBAZ& image, const sortlast::PixelRect& r, DepthKind kind,
  GLint drawFbo, GLenum drawBuffer, bool solidBackground)
{
  vtkOpenGLState* ostate = win->GetState();
  const int w = r.X1 - r.X0, h = r.Y1 - r.Y0;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  this->Color.resize(4 * n);
  const bool packed = kind != DepthKind::D32F;
  if (packed)
  {
    this->Packed.resize(n);
  }
  else
  {
    this->Depth.resize(n);
  }
  while (glGetError() != GL_NO_ERROR)
  {
    // errors of earlier code are not ours to report
  }
  // Client memory, not buffer objects, on both sides of the transfers.
  GLint packBuffer = 0, unpackBuffer = 0, texture = 0;
  glGetIntegerv(GL_PIXEL_PACK_BUFFER_BINDING, &packBuffer);
  glGetIntegerv(GL_PIXEL_UNPACK_BUFFER_BINDING, &unpackBuffer);
  glGetIntegerv(GL_TEXTURE_BINDING_2D, &texture);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);

  // 1. What the target holds in the rectangle (the background), as colour:
  //    over a solid clear one pixel of it tells all (read before anything is
  //    written), else the whole rectangle is read back.
  ostate->PushReadFramebufferBinding();
  ostate->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, drawFbo);
  ostate->vtkglReadBuffer(drawBuffer);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  std::uint32_t background = 0;
  if (solidBackground)
  {
    glReadPixels(x0 + r.X0, y0 + r.Y0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, &background);
  }
  else
  {
    glReadPixels(x0 + r.X0, y0 + r.Y0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, this->Color.data());
  }
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  ostate->PopReadFramebufferBinding();

  // 2. The composite's covered pixels over it (MergeRow).
  const std::uint32_t* solid = solidBackground ? &background : nullptr;
  for (int y = 0; y < h; ++y)
  {
    const std::size_t src = static_cast<std::size_t>(r.Y0 + y) * image.Width + r.X0;
    const std::size_t dst = static_cast<std::size_t>(y) * w;
    const float* z = image.Depth.data() + src;
    const unsigned char* c = image.Color.data() + 4 * src;
    unsigned char* oc = this->Color.data() + 4 * dst;
    switch (kind)
    {
      case DepthKind::D24S8:
        MergeRowD24S8(z, c, oc, this->Packed.data() + dst, w, solid);
        break;
      case DepthKind::D32:
        MergeRowD32(z, c, oc, this->Packed.data() + dst, w, solid);
        break;
      case DepthKind::D24:
        MergeRowAny<DepthKind::D24>(z, c, oc, this->Packed.data() + dst, w, solid);
        break;
      default:
        MergeRowAny<DepthKind::D32F>(z, c, oc, this->Depth.data() + dst, w, solid);
        break;
    }
  }

  // 3. Into the target's own textures (legal while attached: nothing samples
  //    them now), at the rectangle's place in the window.
  const GLint colorTexture =
    AttachmentParameter(drawBuffer, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_NAME);
  const GLint depthTexture =
    AttachmentParameter(GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_NAME);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(colorTexture));
  glTexSubImage2D(
    GL_TEXTURE_2D, 0, x0 + r.X0, y0 + r.Y0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, this->Color.data());
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(depthTexture));
  switch (kind)
  {
    case DepthKind::D24S8:
      glTexSubImage2D(GL_TEXTURE_2D, 0, x0 + r.X0, y0 + r.Y0, w, h, GL_DEPTH_STENCIL,
        GL_UNSIGNED_INT_24_8, this->Packed.data());
      break;
    case DepthKind::D24:
    case DepthKind::D32:
      glTexSubImage2D(GL_TEXTURE_2D, 0, x0 + r.X0, y0 + r.Y0, w, h, GL_DEPTH_COMPONENT,
        GL_UNSIGNED_INT, this->Packed.data());
      break;
    default:
      glTexSubImage2D(GL_TEXTURE_2D, 0, x0 + r.X0, y0 + r.Y0, w, h, GL_DEPTH_COMPONENT,
        GL_FLOAT, this->Depth.data());
      break;
  }
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glBindTexture(GL_TEXTURE_2D, static_cast<GLuint>(texture));
  glBindBuffer(GL_PIXEL_PACK_BUFFER, static_cast<GLuint>(packBuffer));
  glBindBuffer(GL_PIXEL_UNPACK_BUFFER, static_cast<GLuint>(unpackBuffer));
  return glGetError() == GL_NO_ERROR;
}

bool vtkSortLastCompositeDrawer::vtkInternals::Shade(vtkOpenGLRenderWindow* win, int x0, int y0,
  const sortlast::ImageRGBAZ& image, const sortlast::PixelRect& r)
{
  if (!this->Quad)
  {
    this->Quad = new vtkOpenGLQuadHelper(win, nullptr, DrawFS, "");
  }
  else
  {
    win->GetShaderCache()->ReadyShaderProgram(this->Quad->Program);
  }
  if (!this->Quad->Program || !this->Quad->Program->GetCompiled())
  {
    return false;
  }
  if (!this->ColorTexture)
  {
    this->ColorTexture = vtkTextureObject::New();
    this->DepthTexture = vtkTextureObject::New();
  }
  EnsureTexture(this->ColorTexture, win, image.Width, image.Height, 4, VTK_UNSIGNED_CHAR);
  EnsureTexture(this->DepthTexture, win, image.Width, image.Height, 1, VTK_FLOAT);
  UploadRect(
    this->ColorTexture, r, image.Width, GL_RGBA, GL_UNSIGNED_BYTE, image.Color.data());
  UploadRect(this->DepthTexture, r, image.Width, GL_RED, GL_FLOAT, image.Depth.data());
  const int w = r.X1 - r.X0, h = r.Y1 - r.Y0;
  this->ColorTexture->Activate();
  this->DepthTexture->Activate();
  this->Quad->Program->SetUniformi("slColor", this->ColorTexture->GetTextureUnit());
  this->Quad->Program->SetUniformi("slDepth", this->DepthTexture->GetTextureUnit());
  const int origin[2] = { x0, y0 };
  this->Quad->Program->SetUniform2i("slOrigin", origin);

  vtkOpenGLState* ostate = win->GetState();
  vtkOpenGLState::ScopedglEnableDisable depthTest(ostate, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable blend(ostate, GL_BLEND);
  vtkOpenGLState::ScopedglDepthFunc depthFunc(ostate);
  vtkOpenGLState::ScopedglDepthMask depthMask(ostate);
  vtkOpenGLState::ScopedglViewport viewport(ostate);
  vtkOpenGLState::ScopedglScissor scissor(ostate);
  ostate->vtkglEnable(GL_DEPTH_TEST);
  ostate->vtkglDepthFunc(GL_ALWAYS);
  ostate->vtkglDepthMask(GL_TRUE);
  ostate->vtkglDisable(GL_BLEND);
  ostate->vtkglViewport(x0 + r.X0, y0 + r.Y0, w, h);
  ostate->vtkglScissor(x0 + r.X0, y0 + r.Y0, w, h);
  this->Quad->Render();
  this->ColorTexture->Deactivate();
  this->DepthTexture->Deactivate();
  return true;
}

vtkStandardNewMacro(vtkSortLastCompositeDrawer);

vtkSortLastCompositeDrawer::vtkSortLastCompositeDrawer()
  : Internals(new vtkInternals)
{
}

vtkSortLastCompositeDrawer::~vtkSortLastCompositeDrawer()
{
  this->Internals->Release(nullptr);
}

const char* vtkSortLastCompositeDrawer::GetMethodName(int method)
{
  switch (method)
  {
    case AUTOMATIC:
      return "automatic";
    case UPLOAD:
      return "upload";
    case SHADER:
      return "shader";
    default:
      return "none";
  }
}

bool vtkSortLastCompositeDrawer::Draw(vtkRenderer* ren, int x0, int y0,
  const sortlast::ImageRGBAZ& image, const sortlast::PixelRect& active, bool keepDepthOutside)
{
  this->LastMethod = NONE;
  this->LastDepthFormat = "";
  auto* win = ren ? vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow()) : nullptr;
  sortlast::PixelRect r = active;
  r.X0 = std::max(r.X0, 0);
  r.Y0 = std::max(r.Y0, 0);
  r.X1 = std::min(r.X1, image.Width);
  r.Y1 = std::min(r.Y1, image.Height);
  if (!win || r.Empty())
  {
    return win != nullptr;
  }
  vtkInternals& in = *this->Internals;
  if (this->Method != SHADER && !keepDepthOutside && !in.UploadRefused)
  {
    unsigned int drawFbo = 0, drawBuffer = 0;
    win->GetState()->GetCurrentDrawFramebufferState(drawFbo, drawBuffer);
    const DepthKind kind = UploadTarget(static_cast<GLint>(drawFbo), drawBuffer);
    if (kind != DepthKind::Unsupported)
    {
      // What the camera pass's clear left: one colour unless the renderer
      // draws a gradient or texture, or does not clear.
      const bool solid = win->GetErase() && ren->GetErase() && !ren->Transparent() &&
        !ren->GetGradientBackground() && !ren->GetTexturedBackground();
      if (in.Upload(
            win, x0, y0, image, r, kind, static_cast<GLint>(drawFbo), drawBuffer, solid))
      {
        this->LastMethod = UPLOAD;
        this->LastDepthFormat = DepthKindName(kind);
        return true;
      }
      in.UploadRefused = true;
      vtkWarningMacro("OpenGL refused to upload the composite into the framebuffer's textures; "
                      "drawing it with a shader from now on.");
    }
  }
  if (in.Shade(win, x0, y0, image, r))
  {
    this->LastMethod = SHADER;
    return true;
  }
  return false;
}

void vtkSortLastCompositeDrawer::ReleaseGraphicsResources(vtkWindow* w)
{
  this->Internals->Release(w);
}

void vtkSortLastCompositeDrawer::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << GetMethodName(this->Method) << "\n";
  os << indent << "LastMethod: " << GetMethodName(this->LastMethod) << "\n";
  os << indent << "LastDepthFormat: " << this->LastDepthFormat << "\n";
}
